// The operator plans, uploads and flies a waypoint plan from the page alone, against the full-stack
// vehicles of `gateway --sim 2`: three clicks, a drag undone, upload, start, pause, resume, a
// replacement while running (after its change summary) and a confirmed stop.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import {
  startGateway, launchBrowser, openPage, waitForFix, getJson, screenPoint, markerOf, metresBetween, offset,
  seriousAxeViolations, waitText, waitOutcome, TOKEN,
} from './harness.mjs';

const ID = 'sim-1';
/** Distance the vehicle must close on its first waypoint to count as moving toward it, m. */
const CLOSED_M = 8;

let gateway;
let browser;
before(async () => {
  gateway = await startGateway(['--sim', '2', '--sim-time-scale', '5', '--no-neptus']);
  browser = await launchBrowser();
});
after(async () => {
  await browser?.close();
  await gateway?.stop();
});

async function waypointPositions(page) {
  return page.$$eval('[data-testid$="-position"][data-lat]', (els) => els.map((el) => ({ lat: Number(el.dataset.lat), lon: Number(el.dataset.lon) })));
}

test('an operator plans, uploads, starts, pauses, resumes, replaces and stops a waypoint plan from the page', async (t) => {
  const ui = await openPage(browser, gateway, { token: TOKEN });
  const { page } = ui;

  await t.test('the token in the address is kept and taken out of the address bar', async () => {
    assert.equal(await page.evaluate(() => window.location.hash), '');
    await waitText(page, 'sign-in-status', /Signed in/);
  });

  const start = await waitForFix(gateway, ID);
  await t.test('the vehicle is selected by clicking it on the map', async () => {
    await page.waitForFunction((id) => document.querySelector(`[data-vehicle-id="${id}"]`), ID);
    // Zoom out one step with the map's own control so the plan's legs fit.
    await page.getByRole('button', { name: 'Zoom out' }).click();
    await page.locator(`[data-vehicle-id="${ID}"]`).click();
    await waitText(page, 'status-vehicle', new RegExp(ID));
    await ui.shot('planner-selected');
  });

  // Three waypoints: north of the vehicle, then east, out of the other vehicle's way.
  const targets = [offset(start, 50, -20), offset(start, 90, -20), offset(start, 90, 30)];
  await t.test('three waypoints are planned by clicking the map', async () => {
    await page.getByTestId('add-waypoints-tool').click();
    for (const p of targets) {
      const s = await screenPoint(page, p);
      await page.mouse.click(s.x, s.y);
    }
    await page.waitForFunction(() => document.querySelectorAll('[data-testid="waypoint-list"] > li').length === 3);
    const got = await waypointPositions(page);
    got.forEach((p, i) => assert.ok(metresBetween(p, targets[i]) < 2, `waypoint ${i + 1} at ${JSON.stringify(p)}`));
    const length = Number(await page.getByTestId('plan-stats').getAttribute('data-length-m'));
    assert.ok(Math.abs(length - 90) < 5, `plan length ${length} m`);
    await page.keyboard.press('Escape');
    assert.equal(await page.getByTestId('add-waypoints-tool').getAttribute('aria-pressed'), 'false', 'Escape ends the tool');
    await ui.shot('planner-three-waypoints');
  });

  await t.test('a waypoint is moved by dragging it, and the move is undone', async () => {
    const before_ = (await waypointPositions(page))[1];
    const handle = await page.getByTestId('waypoint-handle-1').boundingBox();
    const x = handle.x + handle.width / 2;
    const y = handle.y + handle.height / 2;
    await page.mouse.move(x, y);
    await page.mouse.down();
    for (let k = 1; k <= 10; k += 1) await page.mouse.move(x + 6 * k, y, { steps: 1 });
    await page.mouse.up();
    await page.waitForFunction((b) => {
      const el = document.querySelector('[data-testid="waypoint-1-position"]');
      return el && Math.abs(Number(el.dataset.lon) - b.lon) > 1e-5;
    }, before_);
    const moved = (await waypointPositions(page))[1];
    assert.ok(metresBetween(before_, moved) > 10, `moved ${metresBetween(before_, moved)} m`);
    await ui.shot('planner-dragged');
    await page.keyboard.press('Control+z');
    await page.waitForFunction((b) => {
      const el = document.querySelector('[data-testid="waypoint-1-position"]');
      return el && Math.abs(Number(el.dataset.lon) - b.lon) < 1e-9 && Math.abs(Number(el.dataset.lat) - b.lat) < 1e-9;
    }, before_);
    assert.equal((await waypointPositions(page)).length, 3);
    await ui.shot('planner-undone');
  });

  await t.test('the plan is uploaded and the page shows the vehicle runs exactly it', async () => {
    await page.getByTestId('upload-button').click();
    const text = await waitOutcome(page, 'upload-result', 'accepted');
    assert.match(text, /revision 1/);
    await page.waitForFunction(() => document.querySelector('[data-testid="sync-state"]')?.dataset.state === 'same', null, { timeout: 10000 });
    const { body: missions } = await getJson(gateway, `/api/vehicles/${ID}/missions`);
    assert.equal(missions.length, 1);
    assert.equal(missions[0].plan.waypoints.length, 3);
    await ui.shot('planner-uploaded');
  });

  await t.test('start: the vehicle moves toward the first waypoint', async () => {
    const from = await markerOf(page, ID);
    await page.getByTestId('cmd-start').click();
    assert.match(await waitOutcome(page, 'command-result', 'accepted'), /start: accepted/);
    await page.waitForFunction(({ id, target, from: f, closed }) => {
      const el = document.querySelector(`[data-vehicle-id="${id}"]`);
      const d = (p) => Math.hypot((p.lat - target.lat) * 111320, (p.lon - target.lon) * 111320 * Math.cos((target.lat * Math.PI) / 180));
      return el && d({ lat: Number(el.dataset.lat), lon: Number(el.dataset.lon) }) < d(f) - closed;
    }, { id: ID, target: targets[0], from, closed: CLOSED_M }, { timeout: 60000 });
    await waitText(page, 'status-mode', /executing/);
    await ui.shot('planner-started');
  });

  await t.test('pause: the mode shows paused; resume: executing again', async () => {
    await page.getByTestId('cmd-pause').click();
    await waitOutcome(page, 'command-result', 'accepted');
    await waitText(page, 'status-mode', /^paused$/);
    await ui.shot('planner-paused');
    await page.getByTestId('cmd-resume').click();
    await waitOutcome(page, 'command-result', 'accepted');
    await waitText(page, 'status-mode', /^executing$/);
  });

  await t.test('a new plan replaces the running one after its change summary', async () => {
    await page.getByTestId('add-waypoints-tool').click();
    const s = await screenPoint(page, offset(start, 50, 30));
    await page.mouse.click(s.x, s.y);
    await page.keyboard.press('Escape');
    await page.waitForFunction(() => document.querySelectorAll('[data-testid="waypoint-list"] > li').length === 4);
    await page.waitForFunction(() => document.querySelector('[data-testid="sync-state"]')?.dataset.state === 'differs');
    await page.getByTestId('upload-button').click();
    const summary = page.getByTestId('replace-summary');
    await summary.waitFor();
    assert.match(await summary.textContent(), /1 added \(#4\)/);
    await ui.shot('planner-replace-summary');
    await page.getByTestId('confirm-ok').click();
    assert.match(await waitOutcome(page, 'upload-result', 'accepted'), /revision 2/);
    await page.waitForFunction(() => document.querySelector('[data-testid="sync-state"]')?.dataset.state === 'same', null, { timeout: 10000 });
    await waitText(page, 'status-mode', /^executing$/);
  });

  await t.test('stop asks for confirmation, then the vehicle stops', async () => {
    await page.getByTestId('cmd-stop').click();
    await page.getByTestId('confirm-dialog').waitFor();
    await ui.shot('planner-stop-confirm');
    await page.getByTestId('confirm-ok').click();
    await waitOutcome(page, 'command-result', 'accepted');
    await page.waitForFunction(() => document.querySelector('[data-testid="status-mission-state"]')?.dataset.state === 'stopped', null, { timeout: 15000 });
    await page.waitForFunction(() => /command:stop accepted/.test(document.querySelector('[data-testid="event-list"]')?.textContent ?? ''), null, { timeout: 10000 });
    await ui.shot('planner-stopped');
  });

  await t.test('no serious accessibility violations and no console errors', async () => {
    assert.deepEqual(await seriousAxeViolations(page), []);
    assert.deepEqual(ui.errors, []);
  });
  await ui.context.close();
});
