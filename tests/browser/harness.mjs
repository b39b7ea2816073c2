// Shared by the browser tests: start a real gateway on free loopback ports and open Chromium.
import { spawn } from 'node:child_process';
import { createServer } from 'node:net';
import { mkdtempSync, rmSync, mkdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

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
  const args = ['--http', `127.0.0.1:${httpPort}`, '--zenoh-listen', `tcp/127.0.0.1:${zenohPort}`,
    '--data-dir', dataDir, '--token', 'browser-test-token', ...extraArgs];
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
    token: 'browser-test-token',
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
