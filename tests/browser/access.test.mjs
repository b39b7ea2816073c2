// What the page refuses and what it says it cannot do: read-only without the token (the gateway
// refuses a direct attempt too), a refused token asked for again, a waypoint deeper than the
// vehicle's limit shown at its field with nothing uploaded; files in and out, the map's tools; what
// the gateway does not offer. The sidescan and the set-points are shown under way in
// inspection.test.mjs.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFile } from 'node:fs/promises';
import {
  startGateway, launchBrowser, openPage, getJson, screenPoint, offset, gatewayOffers, ORIGIN,
  seriousAxeViolations, waitText, waitOutcome, TOKEN,
} from './harness.mjs';

const ID = 'sim-1';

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

async function addWaypoints(page, points) {
  await page.getByTestId('add-waypoints-tool').click();
  for (const p of points) {
    const s = await screenPoint(page, p);
    await page.mouse.click(s.x, s.y);
  }
  await page.keyboard.press('Escape');
  await page.waitForFunction((n) => document.querySelectorAll('[data-testid="waypoint-list"] > li').length === n, points.length);
}

test('without the token the page is read-only and the gateway refuses a direct attempt', async () => {
  const ui = await openPage(browser, gateway);
  const { page } = ui;
  ui.expect(401);
  await waitText(page, 'sign-in-status', /Read-only/);
  await waitText(page, 'status-vehicle', /sim-/);
  for (const c of ['start', 'pause', 'resume', 'stop', 'abort']) {
    assert.equal(await page.getByTestId(`cmd-${c}`).isDisabled(), true, `${c} is disabled`);
  }
  assert.equal(await page.getByTestId('upload-button').isDisabled(), true);
  assert.match(await page.getByTestId('commands-note').textContent(), /Read-only/);
  const direct = await page.evaluate(async (id) => {
    const res = await fetch(`/api/vehicles/${id}/commands`, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: '{"command": "start"}' });
    return res.status;
  }, ID);
  assert.equal(direct, 401);
  await ui.shot('access-read-only');
  assert.deepEqual(await seriousAxeViolations(page), []);
  assert.deepEqual(ui.errors, []);
  await ui.context.close();
});

test('a token the gateway refuses is asked for again', async () => {
  const ui = await openPage(browser, gateway);
  const { page } = ui;
  ui.expect(401);
  await page.getByTestId('token-input').fill('not-the-token');
  await page.getByTestId('sign-in-button').click();
  await waitText(page, 'sign-in-status', /Signed in/);
  await page.getByTestId(`vehicle-${ID}`).click();
  await page.getByTestId('cmd-start').click();
  await waitOutcome(page, 'command-result', 'unauthorized');
  await waitText(page, 'sign-in-status', /refused the token/);
  assert.equal(await page.getByTestId('cmd-start').isDisabled(), true);
  assert.equal(await page.evaluate(() => document.activeElement?.dataset.testid), 'token-input');
  await page.getByTestId('token-input').fill(TOKEN);
  await page.getByTestId('sign-in-button').click();
  await waitText(page, 'sign-in-status', /Signed in/);
  assert.equal(await page.getByTestId('cmd-start').isDisabled(), false);
  assert.deepEqual(ui.errors, []);
  await ui.context.close();
});

test('a waypoint deeper than the vehicle\'s limit shows the gateway\'s message at its depth and uploads nothing', async () => {
  const ui = await openPage(browser, gateway, { token: TOKEN });
  const { page } = ui;
  ui.expect(422);
  await page.getByTestId(`vehicle-${ID}`).click();
  const v = (await getJson(gateway, `/api/vehicles/${ID}`)).body;
  const here = { lat: v.lat, lon: v.lon };
  // North-west of the vehicles (sim-2 starts 10 m east of sim-1), clear of their markers.
  await addWaypoints(page, [offset(here, 30, -30), offset(here, 50, -30), offset(here, 50, 0)]);
  await page.getByTestId('waypoint-1-depth').fill('25');
  await page.getByTestId('waypoint-1-depth').press('Enter');
  await page.getByTestId('upload-button').click();
  await waitOutcome(page, 'upload-result', 'invalid');
  const message = await page.getByTestId('waypoint-1-depth-error').textContent();
  assert.match(message, /25.*exceeds the vehicle's 20/);
  assert.equal(await page.getByTestId('waypoint-1-depth').getAttribute('aria-invalid'), 'true');
  assert.equal(await page.getByTestId('waypoint-0-depth-error').isHidden(), true, 'only that waypoint is marked');
  assert.deepEqual((await getJson(gateway, `/api/vehicles/${ID}/missions`)).body, [], 'nothing was uploaded');
  assert.equal((await getJson(gateway, `/api/vehicles/${ID}`)).body.mission?.plan_id ?? null, null);
  await ui.shot('access-too-deep');
  assert.deepEqual(await seriousAxeViolations(page), []);
  assert.deepEqual(ui.errors, []);
  await ui.context.close();
});

test('plans go out as GeoJSON and come back, a QGroundControl plan and a farm are imported, the map measures', async () => {
  const ui = await openPage(browser, gateway, { token: TOKEN });
  const { page } = ui;
  await addWaypoints(page, [offset(ORIGIN, 110, 240), offset(ORIGIN, 130, 240)]);
  await page.getByTestId('waypoint-1-hold').check();
  const [download] = await Promise.all([page.waitForEvent('download'), page.getByTestId('save-geojson-button').click()]);
  const saved = JSON.parse(await readFile(await download.path(), 'utf8'));
  assert.equal(saved.type, 'FeatureCollection');
  assert.equal(saved.features.filter((f) => f.geometry.type === 'Point').length, 2);
  assert.deepEqual(saved.features[2].properties.hold, { duration_s: 30, radius_m: 10 });

  const qgc = {
    fileType: 'Plan', version: 1, groundStation: 'QGroundControl',
    mission: { version: 2, cruiseSpeed: 1.2, items: [
      { type: 'SimpleItem', command: 16, frame: 3, params: [0, 0, 0, null, 58.2505, 11.4505, -3] },
      { type: 'SimpleItem', command: 16, frame: 3, params: [0, 0, 0, null, 58.2508, 11.4505, -3] },
      { type: 'SimpleItem', command: 19, frame: 3, params: [60, 0, 15, 0, 58.2508, 11.4510, -2] },
    ] },
  };
  await page.getByTestId('plan-file-input').setInputFiles({ name: 'survey.plan', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify(qgc)) });
  await waitText(page, 'plan-file-note', /Loaded 3 waypoints/);
  assert.equal(await page.getByTestId('waypoint-0-depth').inputValue(), '3');
  assert.equal(await page.getByTestId('waypoint-2-hold-duration').inputValue(), '60');

  await page.getByTestId('plan-file-input').setInputFiles({ name: 'back.geojson', mimeType: 'application/geo+json', buffer: Buffer.from(JSON.stringify(saved)) });
  await waitText(page, 'plan-file-note', /Loaded 2 waypoints/);
  assert.equal(await page.getByTestId('waypoint-1-hold').isChecked(), true);
  await page.getByTestId('undo-button').click();
  await page.waitForFunction(() => document.querySelectorAll('[data-testid="waypoint-list"] > li').length === 3);
  // Delete removes the selected waypoint.
  await page.getByTestId('waypoint-0-select').click();
  await page.keyboard.press('Delete');
  await page.waitForFunction(() => document.querySelectorAll('[data-testid="waypoint-list"] > li').length === 2);


  await page.getByTestId('measure-tool').click();
  // Clear of the vehicles (which start 100 m north, 250 m east of the origin) and the plan.
  const a = await screenPoint(page, offset(ORIGIN, 75, 235));
  const b = await screenPoint(page, offset(ORIGIN, 75, 275));
  await page.mouse.click(a.x, a.y);
  await page.mouse.move(b.x, b.y);
  await page.mouse.click(b.x, b.y);
  const m = await page.getByTestId('measure-result').evaluate((el) => ({ ...el.dataset }));
  assert.ok(Math.abs(Number(m.distanceM) - 40) < 1, `measured ${m.distanceM} m`);
  assert.ok(Math.abs(Number(m.bearingDeg) - 90) < 1, `bearing ${m.bearingDeg}`);
  assert.match(await page.getByTestId('cursor-readout').textContent(), /° N, .*° E/);
  // A farm as GeoJSON lines and buoys becomes the inspection's prior.
  const farm = { type: 'FeatureCollection', features: [] };
  for (const [k, east] of [[0, 240], [1, 250]]) {
    const s = offset(ORIGIN, 110, east);
    const e = offset(ORIGIN, 140, east);
    farm.features.push({ type: 'Feature', geometry: { type: 'LineString', coordinates: [[s.lon, s.lat], [e.lon, e.lat]] }, properties: { line: k } });
    for (const n of [110, 125, 140]) {
      const b = offset(ORIGIN, n, east);
      farm.features.push({ type: 'Feature', geometry: { type: 'Point', coordinates: [b.lon, b.lat] }, properties: {} });
    }
  }
  await page.getByTestId('tab-inspection').click();
  await page.getByTestId('farm-file-input').setInputFiles({ name: 'farm.geojson', mimeType: 'application/geo+json', buffer: Buffer.from(JSON.stringify(farm)) });
  await waitText(page, 'farm-file-note', /Imported 2 lines/);
  const summary = await page.getByTestId('farm-summary').evaluate((el) => ({ ...el.dataset }));
  assert.ok(Math.abs(Number(summary.lineLengthM) - 30) < 0.5, `length ${summary.lineLengthM}`);
  assert.ok(Math.abs(Number(summary.headingDeg)) < 0.5 || Math.abs(Number(summary.headingDeg) - 360) < 0.5, `heading ${summary.headingDeg}`);
  assert.ok(Math.abs(Number(await page.getByTestId('farm-spacing_m').inputValue()) - 10) < 0.1);
  assert.equal(await page.locator('path.prior-buoy').count(), 6);
  await ui.shot('access-files-and-measure');
  assert.deepEqual(ui.errors, []);
  await ui.context.close();
});

test('what the gateway does not offer or has not got is said on the page, without console errors', async () => {
  const ui = await openPage(browser, gateway, { token: TOKEN });
  const { page } = ui;
  const notes = { waterfall: '/api/vehicles/{id}/sonar', 'map-notes': '/api/tiles', 'farm-layers-notes': '/api/vehicles/{id}/farm/visits' };
  for (const [testid, path] of Object.entries(notes)) {
    if (!(await gatewayOffers(gateway, 'get', path))) await waitText(page, testid === 'waterfall' ? 'waterfall-note' : testid, /not available from this gateway/);
  }
  await waitText(page, 'plots-note', /Set-points: not available|^$/);
  // This gateway was started without --tiles: the page says so and keeps its offline grid.
  await waitText(page, 'map-notes', /no tile file/);
  assert.deepEqual(ui.errors, []);
  await ui.context.close();
});
