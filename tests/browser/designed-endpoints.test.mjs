// The page against the gateway endpoints it is designed for but this gateway does not have yet
// (README "HTTP API" lists what exists): each is faked inside the browser with the JSON shape the
// page expects, so the page's side of the contract is checked now. The must-show tests in
// inspection.test.mjs and access.test.mjs run against the real endpoints once they exist.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { startGateway, launchBrowser, openPage, getJson, offset, ORIGIN, waitText, TOKEN } from './harness.mjs';

/** A 1x1 PNG, the tile every faked tile request gets. */
const PNG = Buffer.from('iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8DwHwAFBQIAX8jx0gAAAABJRU5ErkJggg==', 'base64');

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

/** The path a preview answers: fixes, the circuit, a pass on each side of one line, a turn, the return. */
function previewBody(plan) {
  const c = { lat: plan.inspection.farm.center_lat, lon: plan.inspection.farm.center_lon };
  const line = (segment, points, extra = {}) => ({
    type: 'Feature', geometry: { type: 'LineString', coordinates: points.map(([n, e]) => { const p = offset(c, n, e); return [p.lon, p.lat]; }) },
    properties: { segment, ...extra },
  });
  const fix = (name, n, e) => { const p = offset(c, n, e); return { type: 'Feature', geometry: { type: 'Point', coordinates: [p.lon, p.lat] }, properties: { segment: 'gps_fix', name } }; };
  return {
    plan_id: plan.plan_id,
    hash: 'f'.repeat(64),
    length_m: 420,
    estimated_duration_s: 780,
    path: {
      type: 'FeatureCollection',
      features: [
        fix('home fix', -20, -3), line('transit', [[-20, -3], [-30, -20]]), fix('fix under way', -30, -20),
        line('survey', [[-30, -20], [30, -20], [30, 20], [-30, 20], [-30, -20]]),
        line('line', [[-14, -8], [14, -8]], { line: 0, side: 'port' }), line('turn', [[14, -8], [18, -5], [14, -2]]),
        line('line', [[14, -2], [-14, -2]], { line: 0, side: 'starboard' }), line('return', [[-14, -2], [-20, -3]]),
      ],
    },
  };
}

async function fakeEndpoints(page) {
  const { body: openapi } = await getJson(gateway, '/api/openapi.json');
  openapi.paths['/api/plans/preview'] = { post: {} };
  openapi.paths['/api/tiles'] = { get: {} };
  openapi.paths['/api/vehicles/{id}/sonar'] = { get: {} };
  openapi.paths['/api/vehicles/{id}/farm/visits'] = { get: {} };
  await page.route('**/api/openapi.json', (route) => route.fulfill({ json: openapi }));
  await page.route('**/api/plans/preview**', (route) => route.fulfill({ json: previewBody(JSON.parse(route.request().postData())) }));
  await page.route('**/api/tiles', (route) => route.fulfill({ json: { url: '/tiles/{z}/{x}/{y}', format: 'png', minzoom: 0, maxzoom: 19, name: 'Gullmarsfjorden', attribution: 'test tiles' } }));
  await page.route('**/tiles/*/*/*', (route) => route.fulfill({ body: PNG, contentType: 'image/png' }));
  await page.route('**/api/vehicles/*/farm/visits', (route) => {
    const b = offset(ORIGIN, 120, 250);
    route.fulfill({ json: [{ plan_id: 'inspect-last-week', revision: 99, time_unix_s: 1.7e9, map: { vehicle_id: 'sim-1', time_unix_s: 1.7e9, buoys: [{ id: 0, ...b, north_m: 120, east_m: 250, cov_ne_m2: [[0.1, 0], [0, 0.1]], count: 9 }], lines: [] } }] });
  });
  await page.routeWebSocket(/\/api\/vehicles\/[^/]+\/sonar$/, (ws) => {
    let n = 0;
    const timer = setInterval(() => {
      n += 1;
      const samples = Array.from({ length: 256 }, (_, k) => (k * 7 + n * 13) % 200);
      ws.send(JSON.stringify({
        vehicle_id: 'sim-1', time_unix_s: Date.now() / 1000, range_m: 40, port: samples, starboard: samples,
        detections: n % 3 === 0 ? [{ side: 'port', range_m: 5, kind: 'rope' }] : [],
      }));
      if (n >= 40) clearInterval(timer);
    }, 50);
    ws.onClose(() => clearInterval(timer));
  });
}

test('the page uses the designed endpoints when the gateway offers them', async (t) => {
  const ui = await openPage(browser, gateway, { token: TOKEN, setup: fakeEndpoints });
  const { page } = ui;

  await t.test('gateway map tiles appear as a base layer and load', async () => {
    await page.getByLabel('Gateway map: Gullmarsfjorden').check();
    await page.waitForFunction(() => [...document.querySelectorAll('.leaflet-tile-container img')].some((img) => img.complete && img.src.includes('/tiles/')));
  });

  await t.test('the inspection preview draws the flown path and its duration', async () => {
    await page.getByTestId('tab-inspection').click();
    await page.getByTestId('place-buoys-tool').click();
    const box = await page.getByTestId('map').boundingBox();
    // Beside the vehicles, which the map is centred on.
    await page.mouse.click(box.x + box.width / 2 - 150, box.y + box.height / 2 + 60);
    await page.mouse.click(box.x + box.width / 2 - 140, box.y + box.height / 2 - 40);
    await page.getByTestId('preview-button').click();
    await waitText(page, 'preview-note', /Preview: 420 m, about 13 min/);
    assert.equal(await page.locator('path.preview-line').count(), 2);
    assert.equal(await page.locator('path.preview-turn').count(), 1);
    assert.equal(await page.locator('path.preview-return').count(), 1);
    assert.equal(await page.locator('path.preview-fix').count(), 2);
    await ui.shot('designed-preview');
  });

  await t.test('the waterfall shows the pings and their detections', async () => {
    await page.getByTestId('vehicle-sim-1').click();
    await page.waitForFunction(() => Number(document.querySelector('[data-testid="waterfall"]').dataset.pings) >= 20, null, { timeout: 20000 });
    assert.ok(Number(await page.getByTestId('waterfall').getAttribute('data-detections')) > 0);
    await ui.shot('designed-waterfall');
  });

  await t.test('an earlier visit\'s map is drawn when its layer is on', async () => {
    await page.getByTestId('layer-visit').check();
    // The fake answers every vehicle with the same visit: one buoy each.
    await page.waitForFunction(() => document.querySelectorAll('path.farm-visit-buoy').length === 2);
    assert.doesNotMatch(await page.getByTestId('farm-layers-notes').textContent(), /Earlier visits/);
  });
  assert.deepEqual(ui.errors, []);
  await ui.context.close();
});
