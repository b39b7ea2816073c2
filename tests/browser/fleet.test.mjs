// The browser map shows the simulated vehicles of `gateway --sim 2`: idle at the surface at
// start (the full stack waits for the operator's plan), then moving live once given one.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { join } from 'node:path';
import { startGateway, launchBrowser, artifactsDir } from './harness.mjs';

const IDS = ['sim-1', 'sim-2'];
/** Kristineberg's farm origin (the gateway's default --sim-scenario), degrees. */
const ORIGIN = [58.249721, 11.44624];
/** A vehicle has a GPS fix when its position is known this well, m. */
const FIX_STD_M = 2.5;
/** Distance a marker must travel to count as moving, m (GPS noise at the surface is a few m). */
const MOVED_M = 15;

async function markerPositions(page) {
  return page.$$eval('[data-vehicle-id]', (els) =>
    Object.fromEntries(els.map((el) => {
      const box = el.getBoundingClientRect();
      return [el.dataset.vehicleId, { x: box.x, y: box.y, lat: Number(el.dataset.lat), lon: Number(el.dataset.lon), mode: el.dataset.mode }];
    })));
}

function metresBetween(a, b) {
  const dn = (b.lat - a.lat) * 111320;
  const de = (b.lon - a.lon) * 111320 * Math.cos((a.lat * Math.PI) / 180);
  return Math.hypot(dn, de);
}

async function api(gateway, method, path, body) {
  const res = await fetch(`${gateway.url}${path.slice(1)}`, {
    method,
    headers: { 'Content-Type': 'application/json', Authorization: `Bearer ${gateway.token}` },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const json = await res.json();
  assert.equal(res.status, 200, `${method} ${path}: ${JSON.stringify(json)}`);
  return json;
}

/** A two-waypoint plan 60 m north, then 40 m east, of the farm origin at 2 m depth. */
function plan(id) {
  const point = (n, e) => ({
    lat: ORIGIN[0] + n / 111320,
    lon: ORIGIN[1] + e / (111320 * Math.cos((ORIGIN[0] * Math.PI) / 180)),
    depth_m: 2,
    speed_mps: 1,
    sensors: ['sidescan'],
  });
  return { plan_id: `browser-${id}`, waypoints: [point(60, 0), point(60, 40)] };
}

async function waitForFix(gateway, id) {
  const deadline = Date.now() + 30000;
  for (;;) {
    const v = await (await fetch(`${gateway.url}api/vehicles/${id}`)).json();
    if (Number.isFinite(v.position_std_m) && v.position_std_m <= FIX_STD_M) return;
    if (Date.now() > deadline) throw new Error(`${id} got no GPS fix: ${JSON.stringify(v)}`);
    await new Promise((r) => setTimeout(r, 200));
  }
}

test('two simulated vehicles are shown idle, then as markers that move once given a plan', async () => {
  const gateway = await startGateway(['--sim', '2', '--sim-time-scale', '10', '--no-neptus']);
  const browser = await launchBrowser();
  try {
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    const errors = [];
    page.on('pageerror', (err) => errors.push(err.message));
    await page.goto(gateway.url);
    await page.waitForFunction(() => document.querySelectorAll('[data-vehicle-id]').length === 2, null, { timeout: 15000 });
    const first = await markerPositions(page);
    assert.deepEqual(Object.keys(first).sort(), IDS);
    for (const id of IDS) assert.equal(first[id].mode, 'idle', `${id} waits for a plan`);
    await page.screenshot({ path: join(artifactsDir, 'fleet-idle.png') });

    for (const id of IDS) await waitForFix(gateway, id);
    const fixed = await markerPositions(page);
    for (const id of IDS) {
      const put = await api(gateway, 'PUT', `/api/vehicles/${id}/mission`, plan(id));
      assert.equal(put.accepted, true, JSON.stringify(put));
      const ack = await api(gateway, 'POST', `/api/vehicles/${id}/commands`, { command: 'start' });
      assert.equal(ack.accepted, true, JSON.stringify(ack));
    }
    await page.waitForFunction(
      ({ before, movedM }) => {
        const els = [...document.querySelectorAll('[data-vehicle-id]')];
        return els.length === 2 && els.every((el) => {
          const b = before[el.dataset.vehicleId];
          if (!b || el.dataset.mode !== 'executing') return false;
          const dn = (Number(el.dataset.lat) - b.lat) * 111320;
          const de = (Number(el.dataset.lon) - b.lon) * 111320 * Math.cos((b.lat * Math.PI) / 180);
          return Math.hypot(dn, de) >= movedM;
        });
      },
      { before: fixed, movedM: MOVED_M },
      { timeout: 60000 },
    );
    const later = await markerPositions(page);
    for (const id of IDS) {
      assert.ok(metresBetween(fixed[id], later[id]) >= MOVED_M, `${id} did not move ${MOVED_M} m`);
      assert.equal(later[id].mode, 'executing');
    }
    // The offline base layer: a grid is drawn even though no tiles are loaded.
    const gridTiles = await page.$$eval('.leaflet-tile-container canvas', (c) => c.length);
    assert.ok(gridTiles > 0, 'the grid base layer is drawn');
    await page.screenshot({ path: join(artifactsDir, 'fleet.png') });
    assert.deepEqual(errors, [], `page errors: ${errors.join('; ')}`);
  } finally {
    await browser.close();
    await gateway.stop();
  }
});
