// Shared by the browser tests: start a real gateway on free loopback ports and open Chromium.
import { spawn } from 'node:child_process';
import { createServer } from 'node:net';
import { mkdtempSync, rmSync, mkdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import assert from 'node:assert/strict';

const here = dirname(fileURLToPath(import.meta.url));
export const artifactsDir = join(here, 'artifacts');
mkdirSync(artifactsDir, { recursive: true });

/** Where the workspace's binaries are: KELPIE_BIN_DIR, set by the README's test command. */
export function binDir() {
  const dir = process.env.KELPIE_BIN_DIR;
  if (!dir) throw new Error('KELPIE_BIN_DIR is not set: run the browser tests through the README test command');
  return dir;
}

export function freePort() {
  return new Promise((resolve, reject) => {
    const server = createServer();
    server.once('error', reject);
    server.listen(0, '127.0.0.1', () => {
      const { port } = server.address();
      server.close(() => resolve(port));
    });
  });
}

/** Start `gateway` with extra args; resolves once its HTTP API answers. */
export async function startGateway(extraArgs = []) {
  const httpPort = await freePort();
  const zenohPort = await freePort();
  const dataDir = mkdtempSync(join(tmpdir(), 'kelpie-browser-'));
  const args = ['--http', `127.0.0.1:${httpPort}`, '--zenoh-listen', `tls/127.0.0.1:${zenohPort}`,
    '--data-dir', dataDir, '--token', TOKEN, ...extraArgs];
  const child = spawn(join(binDir(), 'gateway'), args, { stdio: ['ignore', 'inherit', 'inherit'], env: { ...process.env, RUST_LOG: 'warn' } });
  const url = `http://127.0.0.1:${httpPort}/`;
  const deadline = Date.now() + 20000;
  for (;;) {
    try {
      const res = await fetch(`${url}api/vehicles`);
      if (res.ok) break;
    } catch {
      // not up yet
    }
    if (Date.now() > deadline) {
      child.kill('SIGKILL');
      throw new Error('the gateway did not come up within 20 s');
    }
    await new Promise((r) => setTimeout(r, 200));
  }
  return {
    url,
    token: TOKEN,
    async stop() {
      child.kill('SIGKILL');
      rmSync(dataDir, { recursive: true, force: true });
    },
  };
}

/** Debian's chromium, headless, with the flags that keep it off the network. */
export async function launchBrowser() {
  return chromium.launch({
    executablePath: process.env.KELPIE_CHROMIUM ?? '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-component-update',
      '--disable-sync', '--no-first-run', '--disable-quic'],
  });
}

/** The operator token every test gateway is started with. */
export const TOKEN = 'browser-test-token';
/** Kristineberg's farm origin (the gateway's default --sim-scenario), degrees. */
export const ORIGIN = { lat: 58.249721, lon: 11.44624 };
/** A vehicle has a GPS fix when its position is known this well, m. */
export const FIX_STD_M = 2.5;

/** A console line that only reports an HTTP status the test asked for (the browser logs every 4xx). */
function expectedStatusLine(text, statuses) {
  const m = /Failed to load resource: the server responded with a status of (\d+)/.exec(text);
  return m !== null && statuses.has(Number(m[1]));
}

/**
 * Open the page in a fresh context, collecting page errors and console errors; `token` puts the
 * operator token in the address fragment as scripts/demo's URL does. `expect(status)` declares an
 * HTTP error status the test provokes on purpose (a 422, a 401), whose console line is then allowed.
 * `setup(page)` runs before the page loads (e.g. to route requests).
 */
export async function openPage(browser, gateway, { token = null, viewport = { width: 1280, height: 900 }, setup = null } = {}) {
  const context = await browser.newContext({ viewport, acceptDownloads: true });
  const page = await context.newPage();
  if (setup) await setup(page);
  const errors = [];
  const allowed = new Set();
  page.on('pageerror', (err) => errors.push(`pageerror: ${err.message}`));
  page.on('console', (msg) => {
    if (msg.type() === 'error' && !expectedStatusLine(msg.text(), allowed)) errors.push(`console: ${msg.text()}`);
  });
  await page.goto(`${gateway.url}${token ? `#token=${token}` : ''}`);
  // Both vehicles shown with a known position (the map centres on the first that has one).
  await page.waitForFunction(() => {
    const els = [...document.querySelectorAll('[data-vehicle-id]')];
    return els.length >= 2 && els.every((el) => el.dataset.stdM !== '' && Number(el.dataset.stdM) <= 20);
  }, null, { timeout: 30000 });
  return {
    page,
    context,
    errors,
    expect(status) {
      allowed.add(status);
    },
    async shot(name) {
      await page.screenshot({ path: join(artifactsDir, `${name}.png`) });
    },
  };
}

/** Accessibility violations of impact serious or critical found by axe-core in the page as it is. */
export async function seriousAxeViolations(page) {
  await page.addScriptTag({ path: join(here, 'node_modules/axe-core/axe.min.js') });
  const result = await page.evaluate(async () => window.axe.run(document, { resultTypes: ['violations'] }));
  return result.violations
    .filter((v) => v.impact === 'serious' || v.impact === 'critical')
    .map((v) => `${v.id} (${v.impact}): ${v.help} at ${v.nodes.slice(0, 3).map((n) => n.target.join(' ')).join(', ')}`);
}

/** GET a gateway JSON endpoint (read-only checks of what the page did). */
export async function getJson(gateway, path) {
  const res = await fetch(`${gateway.url}${path.replace(/^\//, '')}`);
  return { status: res.status, body: await res.json() };
}

/** Wait until a vehicle's position is known within FIX_STD_M. */
export async function waitForFix(gateway, id, timeoutMs = 60000) {
  const deadline = Date.now() + timeoutMs;
  for (;;) {
    const { body: v } = await getJson(gateway, `/api/vehicles/${id}`);
    if (Number.isFinite(v.position_std_m) && v.position_std_m <= FIX_STD_M) return v;
    if (Date.now() > deadline) throw new Error(`${id} got no GPS fix: ${JSON.stringify(v)}`);
    await new Promise((r) => setTimeout(r, 200));
  }
}

/** Whether the gateway's OpenAPI document lists `method path`. */
export async function gatewayOffers(gateway, method, path) {
  const { body } = await getJson(gateway, '/api/openapi.json');
  return Boolean(body.paths?.[path]?.[method]);
}

/** Metres between two {lat, lon} on a local plane (enough over a farm). */
export function metresBetween(a, b) {
  const dn = (b.lat - a.lat) * 111320;
  const de = (b.lon - a.lon) * 111320 * Math.cos((a.lat * Math.PI) / 180);
  return Math.hypot(dn, de);
}

/** {lat, lon} of a point `north_m`, `east_m` from `from`. */
export function offset(from, north_m, east_m) {
  return { lat: from.lat + north_m / 111320, lon: from.lon + east_m / (111320 * Math.cos((from.lat * Math.PI) / 180)) };
}

/** The Kristineberg farm as the README's inspection describes it. */
export const FARM = { center: { lat: 58.250798, lon: 11.450549 }, heading_deg: 6, lines: 2, line_length_m: 28, spacing_m: 10, buoys_per_line: 3 };

/** FARM's first line's end buoys (line 0 lies to port, the other line to starboard). */
export function firstLineEnds() {
  const h = (FARM.heading_deg * Math.PI) / 180;
  const across = -((FARM.lines - 1) / 2) * FARM.spacing_m;
  const half = FARM.line_length_m / 2;
  const at = (along) => offset(FARM.center, along * Math.cos(h) - across * Math.sin(h), along * Math.sin(h) + across * Math.cos(h));
  return { a: at(-half), b: at(half) };
}

/** The page's screen position of a {lat, lon} on its map (to click or drag there). */
export async function screenPoint(page, p) {
  // Wait out a pan or zoom animation: the point must stay put between two looks.
  let last = null;
  let x;
  let y;
  for (let tries = 0; tries < 50; tries += 1) {
    ({ x, y } = await page.evaluate(({ lat, lon }) => window.kelpie.map.latLngToContainerPoint([lat, lon]), p));
    if (last && Math.abs(last.x - x) < 0.5 && Math.abs(last.y - y) < 0.5) break;
    last = { x, y };
    await new Promise((r) => setTimeout(r, 60));
  }
  const box = await page.getByTestId('map').boundingBox();
  return { x: box.x + x, y: box.y + y };
}

/** The position the page shows for vehicle `id`'s marker. */
export async function markerOf(page, id) {
  return page.$eval(`[data-vehicle-id="${id}"]`, (el) => ({ lat: Number(el.dataset.lat), lon: Number(el.dataset.lon), mode: el.dataset.mode }));
}

/** Wait until the element with `testid` has text matching `pattern`. */
export async function waitText(page, testid, pattern, timeout = 30000) {
  await page.waitForFunction(({ t, source }) => new RegExp(source).test(document.querySelector(`[data-testid="${t}"]`)?.textContent ?? ''),
    { t: testid, source: pattern.source }, { timeout });
}

/** Wait for the vehicle's answer shown in `testid` (an output with data-outcome) and check it. */
export async function waitOutcome(page, testid, outcome, timeout = 15000) {
  await page.waitForFunction((t) => {
    const o = document.querySelector(`[data-testid="${t}"]`)?.dataset.outcome;
    return o !== undefined && o !== 'pending';
  }, testid, { timeout });
  const got = await page.getByTestId(testid).evaluate((el) => ({ outcome: el.dataset.outcome, text: el.textContent }));
  assert.equal(got.outcome, outcome, got.text);
  return got.text;
}
