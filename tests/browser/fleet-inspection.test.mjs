// A fleet inspection from the page: the farm described in the inspection planner, both simulated
// vehicles ticked, the lines shared by the gateway (previewed, nothing sent), created and started
// as one run; the panel follows each vehicle's lines and stage until the run completes with every
// line flown; the panel passes axe. The visit's report is then in the Reports list, and its page
// names every line side, shows the API's figures and the buoys on its map, and passes axe.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import {
  startGateway, launchBrowser, openPage, waitForFix, getJson, screenPoint, gatewayOffers,
  seriousAxeViolations, FARM, firstLineEnds, artifactsDir, TOKEN,
} from './harness.mjs';

const IDS = ['sim-1', 'sim-2'];
/** Each vehicle flies one line at 40x: about half a minute of wall time; a loaded machine gets more. */
const RUN_TIMEOUT_MS = 300000;

let gateway;
let browser;
before(async () => {
  gateway = await startGateway(['--sim', '2', '--sim-time-scale', '40', '--no-neptus']);
  browser = await launchBrowser();
});
after(async () => {
  await browser?.close();
  await gateway?.stop();
});

test('a farm shared between two vehicles is flown as one fleet inspection', async (t) => {
  const ui = await openPage(browser, gateway, { token: TOKEN });
  const { page } = ui;
  assert.ok(await gatewayOffers(gateway, 'post', '/api/fleet-inspections'));

  await t.test('the farm is described and the lines shared, nothing sent', async () => {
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
    await page.getByTestId('farm-buoys_per_line').press('Tab');
    await page.getByTestId('inspection-name').fill('fleet-farm');
    await page.getByTestId('inspection-name').press('Tab');
    // Sharing needs a position and a battery reading from each vehicle.
    for (const id of IDS) {
      await waitForFix(gateway, id);
      // Telemetry says 0 % before the first battery reading.
      for (let v = await waitForFix(gateway, id); !(v.battery_fraction > 0.5); v = (await getJson(gateway, `/api/vehicles/${id}`)).body) {
        await new Promise((r) => setTimeout(r, 200));
      }
    }
    await page.getByTestId('fleet-share').click();
    await page.getByTestId('fleet-note').filter({ hasText: 'Tick at least one vehicle' }).waitFor({ timeout: 5000 });
    for (const id of IDS) await page.getByTestId(`fleet-pick-${id}`).check();
    await page.getByTestId('fleet-share').click();
    await page.waitForFunction(() => document.querySelector('[data-testid="fleet-state"]')?.dataset.state === 'planned', null, { timeout: 10000 });
    // Every line to exactly one vehicle (the allocator may leave a vehicle idle when that ends
    // sooner; it decides again from where the vehicles are when the run is created).
    const shares = await page.getByTestId('fleet-shares').textContent();
    const given = [...shares.matchAll(/sim-\d: lines ([\d, ]+);/g)].flatMap((m) => m[1].split(', ').map(Number));
    assert.deepEqual(given.sort(), [0, 1], shares);
    const { body: runs } = await getJson(gateway, '/api/fleet-inspections');
    assert.deepEqual(runs, [], 'a preview creates nothing');
    await ui.shot('fleet-shared');
  });

  await t.test('created and started, the run is followed to its completion', async () => {
    await page.getByTestId('fleet-start').click();
    await page.waitForFunction(() => document.querySelector('[data-testid="fleet-state"]')?.dataset.state === 'running', null, { timeout: 20000 });
    assert.equal(await page.getByTestId('fleet-pause').isDisabled(), false);
    await ui.shot('fleet-running');
    await page.waitForFunction(() => document.querySelector('[data-testid="fleet-state"]')?.dataset.state === 'completed', null, { timeout: RUN_TIMEOUT_MS });
    const { body: run } = await getJson(gateway, '/api/fleet-inspections/fleet-farm');
    assert.equal(run.state, 'completed');
    const flown = run.vehicles.flatMap((v) => Object.entries(v.done).filter(([, s]) => s[0] && s[1]).map(([l]) => Number(l)));
    assert.deepEqual(flown.sort(), [0, 1], JSON.stringify(run.vehicles));
    for (const v of run.vehicles) {
      const text = await page.getByTestId(`fleet-share-${v.vehicle_id}`).textContent();
      assert.match(text, /; completed; flown \d/);
      // Every way in ends at the fix by the farm, so each vehicle of a fleet keeps a depth there.
      assert.ok(Number.isFinite(v.transit_depth_m), JSON.stringify(v));
      assert.ok(text.includes(`; transit at ${v.transit_depth_m} m`), text);
    }
    assert.equal(await page.getByTestId('fleet-stop').isDisabled(), true, 'a completed run cannot be stopped');
    await ui.shot('fleet-completed');
    assert.deepEqual(await seriousAxeViolations(page), []);
    assert.deepEqual(ui.errors, []);
  });

  await t.test('the visit\'s report is listed, and its page shows every line side, the figures and the buoys', async () => {
    // The report is kept a moment after the run ends; the Reports list reads again until it is there.
    await page.getByTestId('report-link-fleet-farm').waitFor({ timeout: 20000 });
    assert.equal(await page.getByTestId('fleet-report').getAttribute('href'), 'report.html?id=fleet-farm');
    const href = await page.getByTestId('report-link-fleet-farm').getAttribute('href');
    const { body: report } = await getJson(gateway, '/api/fleet-inspections/fleet-farm/report');
    const { body: geojson } = await getJson(gateway, '/api/fleet-inspections/fleet-farm/report.geojson');
    const { body: listed } = await getJson(gateway, '/api/inspection-reports');
    assert.equal(report.kept, true);
    assert.equal(listed[0].id, 'fleet-farm');
    assert.match(await page.getByTestId('report-entry-fleet-farm').textContent(),
      new RegExp(`${report.lines_inspected} of ${report.lines.length} lines inspected`));

    const reportPage = await ui.context.newPage();
    const errors = [];
    reportPage.on('pageerror', (err) => errors.push(`pageerror: ${err.message}`));
    reportPage.on('console', (msg) => {
      if (msg.type() === 'error' && !/status of 404/.test(msg.text())) errors.push(`console: ${msg.text()}`);
    });
    await reportPage.goto(new URL(href, gateway.url).href);
    await reportPage.waitForFunction(() => document.querySelector('[data-testid="report"]')?.dataset.state === 'shown', null, { timeout: 10000 });
    assert.equal(await reportPage.getByTestId('report-title').textContent(), 'fleet-farm');

    // Every line of the farm with both its sides.
    assert.equal(report.lines.length, FARM.lines);
    for (const line of report.lines) {
      for (const side of ['port', 'starboard']) {
        const row = reportPage.locator(`[data-testid="report-sides-table"] tr[data-line="${line.line}"][data-side="${side}"]`);
        assert.equal(await row.locator('th').textContent(), `Line ${line.line} ${side}`);
        const share = line.sides.find((s) => s.side === side).inspected_share;
        assert.equal(await row.locator('td').first().textContent(), `${Math.round(share * 100)} %`);
      }
    }
    assert.equal(await reportPage.locator('[data-testid="report-ropes-table"] tbody tr').count(), FARM.lines);

    // The summary figures are the API's.
    const figure = (key) => reportPage.getByTestId(`summary-${key}`).textContent();
    assert.equal(await figure('lines'), `${report.lines_inspected} of ${report.lines.length}`);
    assert.equal(await figure('uncovered'), `${report.uncovered_m.toFixed(1)} m`);
    assert.equal(await figure('buoys-found'), `${report.buoys.found} of ${report.buoys.found + report.buoys.missing}`);
    assert.equal(await figure('buoys-missing'), String(report.buoys.missing));
    assert.equal(report.previous_visit, null);
    assert.equal(await figure('moved'), 'no previous visit');
    assert.equal(listed[0].lines_inspected, report.lines_inspected);
    assert.equal(listed[0].buoys_found, report.buoys.found);
    for (const v of report.vehicles) await reportPage.getByTestId(`report-vehicle-${v.vehicle_id}`).waitFor();

    // The map has the buoys (and the lines) of the report's GeoJSON.
    const kinds = (k) => geojson.features.filter((f) => f.properties.kind === k).length;
    assert.ok(kinds('buoy') > 0, 'the visit mapped buoys');
    assert.equal(await reportPage.locator('#report-map path.report-buoy').count(), kinds('buoy'));
    assert.equal(await reportPage.locator('#report-map path.report-line').count(), kinds('line'));
    assert.equal(await reportPage.locator('#report-map path.report-uncovered').count(), kinds('uncovered'));
    await reportPage.screenshot({ path: `${artifactsDir}/fleet-report.png`, fullPage: true });
    assert.deepEqual(await seriousAxeViolations(reportPage), []);

    // Printed: no controls, the map sized for paper.
    await reportPage.emulateMedia({ media: 'print' });
    assert.equal(await reportPage.getByTestId('report-print').isVisible(), false);
    assert.equal(await reportPage.locator('.leaflet-control-zoom').isVisible(), false);
    await reportPage.screenshot({ path: `${artifactsDir}/fleet-report-print.png`, fullPage: true });
    await reportPage.emulateMedia({ media: 'screen' });

    // An unknown visit is said so, in words.
    await reportPage.goto(`${gateway.url}report.html?id=no-such-visit`);
    await reportPage.waitForFunction(() => document.querySelector('[data-testid="report"]')?.dataset.state === 'error', null, { timeout: 10000 });
    assert.match(await reportPage.getByTestId('report-status').textContent(), /^No such visit: no fleet inspection "no-such-visit"/);
    assert.equal(await reportPage.getByTestId('report-status').getAttribute('role'), 'alert');
    await reportPage.close();
    assert.deepEqual(errors, []);
    assert.deepEqual(ui.errors, []);
  });
});
