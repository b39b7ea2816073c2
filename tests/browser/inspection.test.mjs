// An inspection planned from the farm itself: the operator places the first line's end buoys on the
// map, gives the prior's fields, previews the path the vehicle's own planning code lays out, uploads
// and starts it; the page shows the phases in order, the sidescan waterfall, the depth set-point,
// the raw detections and the mapped buoys with their ellipses and the lines, until the mission
// completes; flown again, the first flight's map is an earlier visit.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import {
  startGateway, launchBrowser, openPage, waitForFix, getJson, screenPoint, gatewayOffers,
  seriousAxeViolations, waitText, waitOutcome, FARM, firstLineEnds, TOKEN,
} from './harness.mjs';

const ID = 'sim-1';
/** Phases of the inspection in the order the vehicle goes through them. */
const PHASES = ['gps_fix', 'survey', 'line', 'return', 'surface'];
/** The whole inspection at 20x takes about a minute of wall time; a loaded machine gets more. */
const MISSION_TIMEOUT_MS = 300000;

let gateway;
let browser;
before(async () => {
  gateway = await startGateway(['--sim', '2', '--sim-time-scale', '20', '--no-neptus']);
  browser = await launchBrowser();
});
after(async () => {
  await browser?.close();
  await gateway?.stop();
});

test('an inspection described by its end buoys is flown through its phases to completion', async (t) => {
  const ui = await openPage(browser, gateway, { token: TOKEN });
  const { page } = ui;
  await page.getByTestId(`vehicle-${ID}`).click();
  await waitText(page, 'status-vehicle', new RegExp(ID));
  // Record every phase the status panel shows, in order, from now on.
  await page.evaluate(() => {
    window.seenPhases = [];
    const el = document.querySelector('[data-testid="status-phase"]');
    const note = () => {
      const p = el.dataset.phase;
      if (p && window.seenPhases[window.seenPhases.length - 1] !== p) window.seenPhases.push(p);
    };
    new MutationObserver(note).observe(el, { attributes: true, childList: true, characterData: true, subtree: true });
  });

  await t.test('the farm is described by its first line\'s end buoys and the prior\'s fields', async () => {
    await page.getByTestId('tab-inspection').click();
    await page.getByTestId('place-buoys-tool').click();
    const { a, b } = firstLineEnds();
    for (const [p, which] of [[a, 'a'], [b, 'b']]) {
      const s = await screenPoint(page, p);
      await page.mouse.click(s.x, s.y);
      await page.getByTestId(`end-buoy-${which}`).waitFor({ timeout: 5000 });
    }
    await page.getByTestId('farm-lines').fill(String(FARM.lines));
    await page.getByTestId('farm-spacing_m').fill(String(FARM.spacing_m));
    await page.getByTestId('farm-buoys_per_line').fill(String(FARM.buoys_per_line));
    await page.getByTestId('farm-rope_depth_m').fill('2');
    await page.getByTestId('farm-rope_depth_m').press('Tab');
    const summary = await page.getByTestId('farm-summary').evaluate((el) => ({ ...el.dataset }));
    assert.ok(Math.abs(Number(summary.headingDeg) - FARM.heading_deg) < 1.5, `heading ${summary.headingDeg}`);
    assert.ok(Math.abs(Number(summary.lineLengthM) - FARM.line_length_m) < 1, `length ${summary.lineLengthM}`);
    assert.equal(await page.locator('path.prior-line').count(), FARM.lines);
    assert.equal(await page.locator('path.prior-buoy').count(), FARM.lines * FARM.buoys_per_line);
    await ui.shot('inspection-described');
  });

  await t.test('the path the vehicle will fly is previewed before upload', async () => {
    assert.ok(await gatewayOffers(gateway, 'post', '/api/plans/preview'));
    await page.getByTestId('preview-button').click();
    await page.waitForFunction(() => document.querySelector('[data-testid="preview-note"]')?.dataset.state === 'shown', null, { timeout: 30000 });
    assert.match(await page.getByTestId('preview-note').textContent(), /Preview: \d+ m, about/);
    assert.ok(await page.locator('path.preview-line').count() >= 2 * FARM.lines, 'a pass on each side of each line');
    assert.ok(await page.locator('path.preview-survey').count() >= 1, 'the circuit');
    assert.ok(await page.locator('path.preview-turn').count() >= 1, 'the turns');
    assert.ok(await page.locator('path.preview-return').count() >= 1, 'the return');
    assert.ok(await page.locator('path.preview-fix').count() >= 1, 'the home fix');
    await ui.shot('inspection-preview');
  });

  await t.test('the inspection is uploaded and started; its phases appear in order', async () => {
    await waitForFix(gateway, ID);
    await page.getByTestId('upload-button').click();
    await waitOutcome(page, 'upload-result', 'accepted');
    await page.waitForFunction(() => document.querySelector('[data-testid="sync-state"]')?.dataset.state === 'same', null, { timeout: 10000 });
    await page.getByTestId('cmd-start').click();
    await waitOutcome(page, 'command-result', 'accepted');
    await page.waitForFunction(() => window.seenPhases.includes('survey'), null, { timeout: 120000 });
    await ui.shot('inspection-survey');
    // Under way with the sidescan on: the waterfall fills and the depth plot has its set-point.
    await page.waitForFunction(() => Number(document.querySelector('[data-testid="waterfall"]').dataset.pings) >= 10, null, { timeout: 60000 });
    await page.waitForFunction(() => Number(document.querySelector('[data-testid="depth-plot"]').dataset.setpointPoints) >= 10, null, { timeout: 60000 });
    await ui.shot('inspection-waterfall-and-setpoint');
    await page.waitForFunction(() => window.seenPhases.includes('line'), null, { timeout: MISSION_TIMEOUT_MS });
    await ui.shot('inspection-line');
  });

  await t.test('buoys with their ellipses and the lines appear, and the mission completes', async () => {
    await page.waitForFunction(() => document.querySelector('[data-testid="status-mission-state"]')?.dataset.state === 'completed', null, { timeout: MISSION_TIMEOUT_MS });
    const seen = await page.evaluate(() => window.seenPhases);
    const order = PHASES.map((p) => seen.indexOf(p));
    assert.ok(order.every((i) => i >= 0), `phases seen: ${seen.join(', ')}`);
    assert.deepEqual([...order].sort((x, y) => x - y), order, `phases in order: ${seen.join(', ')}`);
    await page.waitForFunction((n) => document.querySelectorAll('path.farm-buoy-ellipse').length >= n, FARM.lines * FARM.buoys_per_line - 1, { timeout: 20000 });
    assert.ok(await page.locator('path.farm-line').count() >= FARM.lines);
    assert.ok(await page.locator('path.farm-prior-buoy').count() === FARM.lines * FARM.buoys_per_line, 'the prior is drawn beside the estimate');
    const { body: farm } = await getJson(gateway, `/api/vehicles/${ID}/farm`);
    assert.equal(await page.locator('path.farm-buoy-ellipse').count(), farm.buoys.length + (await getJson(gateway, '/api/vehicles/sim-2/farm')).body.buoys.length);
    assert.ok(farm.buoys.every((b) => Number.isFinite(b.last_seen_unix_s)), 'each buoy says when it was last seen');
    assert.ok(Number(await page.getByTestId('waterfall').getAttribute('data-detections')) > 0, 'detections marked on the waterfall');
    await page.getByTestId('layer-detections').check();
    await page.waitForFunction(() => document.querySelectorAll('path.farm-detection').length > 0, null, { timeout: 20000 });
    await ui.shot('inspection-completed');
    assert.deepEqual(await seriousAxeViolations(page), []);
    assert.deepEqual(ui.errors, []);
  });

  await t.test('flown again, the first flight\'s map is shown as an earlier visit', async () => {
    await page.getByTestId('layer-visit').check();
    await page.getByTestId('inspection-name').fill('kristineberg-again');
    await page.getByTestId('inspection-name').press('Tab');
    await page.getByTestId('upload-button').click();
    await waitOutcome(page, 'upload-result', 'accepted');
    await page.waitForFunction(() => document.querySelectorAll('path.farm-visit-buoy').length > 0, null, { timeout: 30000 });
    await ui.shot('inspection-earlier-visit');
    assert.deepEqual(ui.errors, []);
  });
  await ui.context.close();
});
