// A fleet inspection from the page: the farm described in the inspection planner, both simulated
// vehicles ticked, the lines shared by the gateway (previewed, nothing sent), created and started
// as one run; the panel follows each vehicle's lines and stage until the run completes with every
// line flown; the panel passes axe.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import {
  startGateway, launchBrowser, openPage, waitForFix, getJson, screenPoint, offset, gatewayOffers,
  seriousAxeViolations, TOKEN,
} from './harness.mjs';

const IDS = ['sim-1', 'sim-2'];
/** The Kristineberg farm as the README's inspection describes it. */
const FARM = { center: { lat: 58.250798, lon: 11.450549 }, heading_deg: 6, lines: 2, line_length_m: 28, spacing_m: 10, buoys_per_line: 3 };
/** Each vehicle flies one line at 40x: about half a minute of wall time; a loaded machine gets more. */
const RUN_TIMEOUT_MS = 300000;

function firstLineEnds() {
  const h = (FARM.heading_deg * Math.PI) / 180;
  const across = -((FARM.lines - 1) / 2) * FARM.spacing_m;
  const half = FARM.line_length_m / 2;
  const at = (along) => offset(FARM.center, along * Math.cos(h) - across * Math.sin(h), along * Math.sin(h) + across * Math.cos(h));
  return { a: at(-half), b: at(half) };
}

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
      assert.match(await page.getByTestId(`fleet-share-${v.vehicle_id}`).textContent(), /; completed; flown \d/);
    }
    assert.equal(await page.getByTestId('fleet-stop').isDisabled(), true, 'a completed run cannot be stopped');
    await ui.shot('fleet-completed');
    assert.deepEqual(await seriousAxeViolations(page), []);
    assert.deepEqual(ui.errors, []);
  });
});
