// Map tiles with no internet: a gateway started with --tiles FILE.mbtiles offers the file's tiles as
// a base layer, and the page loads them through the gateway (XYZ addresses, the file's TMS rows).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { startGateway, launchBrowser, openPage, getJson, seriousAxeViolations, TOKEN } from './harness.mjs';

/** Deepest zoom of the test file: every tile of zooms 0-2 is in it (21 tiles). */
const MAX_ZOOM = 2;
/** A 1x1 PNG, every tile of the file. */
const PNG_BASE64 = 'iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8DwHwAFBQIAX8jx0gAAAABJRU5ErkJggg==';

/** An MBTiles file written with Python's standard sqlite3 (the schema of the MBTiles 1.3 spec). */
function writeMbtiles(path) {
  const script = `
import base64, sqlite3, sys
db = sqlite3.connect(sys.argv[1])
db.executescript("CREATE TABLE metadata (name TEXT, value TEXT);"
                 "CREATE TABLE tiles (zoom_level INTEGER, tile_column INTEGER, tile_row INTEGER, tile_data BLOB);")
db.executemany("INSERT INTO metadata VALUES (?, ?)", [("name", "Gullmarsfjorden"), ("format", "png"),
    ("minzoom", "0"), ("maxzoom", sys.argv[2]), ("attribution", "test tiles")])
png = base64.b64decode(sys.argv[3])
for z in range(int(sys.argv[2]) + 1):
    for x in range(2 ** z):
        for y in range(2 ** z):
            db.execute("INSERT INTO tiles VALUES (?, ?, ?, ?)", (z, x, y, png))
db.commit()
`;
  execFileSync('python3', ['-c', script, path, String(MAX_ZOOM), PNG_BASE64]);
}

let dir;
let gateway;
let browser;
before(async () => {
  dir = mkdtempSync(join(tmpdir(), 'kelpie-tiles-'));
  const file = join(dir, 'fjord.mbtiles');
  writeMbtiles(file);
  gateway = await startGateway(['--sim', '2', '--no-neptus', '--tiles', file]);
  browser = await launchBrowser();
});
after(async () => {
  await browser?.close();
  await gateway?.stop();
  if (dir) rmSync(dir, { recursive: true, force: true });
});

test('the gateway\'s map tiles appear as a base layer and load', async () => {
  const { body: info } = await getJson(gateway, '/api/tiles');
  assert.equal(info.url, '/api/tiles/{z}/{x}/{y}');
  assert.equal(info.maxzoom, MAX_ZOOM);
  const ui = await openPage(browser, gateway, { token: TOKEN });
  const { page } = ui;
  await page.getByLabel('Gateway map: Gullmarsfjorden').check();
  await page.waitForFunction(() => [...document.querySelectorAll('.leaflet-tile-container img')]
    .some((img) => img.complete && img.naturalWidth > 0 && img.src.includes('/api/tiles/')), null, { timeout: 20000 });
  await ui.shot('tiles-base-layer');
  assert.deepEqual(await seriousAxeViolations(page), []);
  assert.deepEqual(ui.errors, []);
  await ui.context.close();
});
