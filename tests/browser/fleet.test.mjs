// The browser map shows the simulated vehicles of `gateway --sim 2`, moving live.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { join } from 'node:path';
import { startGateway, launchBrowser, artifactsDir } from './harness.mjs';

async function markerPositions(page) {
  return page.$$eval('[data-vehicle-id]', (els) =>
    Object.fromEntries(els.map((el) => {
      const box = el.getBoundingClientRect();
      return [el.dataset.vehicleId, { x: box.x, y: box.y, lat: Number(el.dataset.lat), lon: Number(el.dataset.lon) }];
    })));
}

test('two simulated vehicles are shown as markers that move', async () => {
  const gateway = await startGateway(['--sim', '2']);
  const browser = await launchBrowser();
  try {
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    const errors = [];
    page.on('pageerror', (err) => errors.push(err.message));
    await page.goto(gateway.url);
    await page.waitForFunction(() => document.querySelectorAll('[data-vehicle-id]').length === 2, null, { timeout: 15000 });
    const first = await markerPositions(page);
    assert.deepEqual(Object.keys(first).sort(), ['sim-1', 'sim-2']);
    await page.waitForFunction(
      (before) => {
        const els = [...document.querySelectorAll('[data-vehicle-id]')];
        return els.length === 2 && els.every((el) => {
          const b = before[el.dataset.vehicleId];
          return b && (Number(el.dataset.lat) !== b.lat || Number(el.dataset.lon) !== b.lon);
        });
      },
      first,
      { timeout: 5000 },
    );
    const later = await markerPositions(page);
    for (const id of ['sim-1', 'sim-2']) {
      const moved = Math.hypot(later[id].lat - first[id].lat, later[id].lon - first[id].lon);
      assert.ok(moved > 0, `${id} did not move`);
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
