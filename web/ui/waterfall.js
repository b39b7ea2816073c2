// The sidescan waterfall of the selected vehicle's recent pings (port on the left, starboard on the
// right, newest at the top) with its detections drawn on them. Reads the gateway's decimated sonar
// stream when it offers one; otherwise says so.
import { h } from '../dom.js';

/** Rows (pings) kept on screen: at 2 pings/s, two minutes. */
const ROWS = 240;
/** Samples drawn per side. */
const SAMPLES = 256;
const DETECTION_COLOR = { rope: [255, 60, 40], buoy: [255, 220, 0] };

export function mountWaterfall({ root, fleet, api }) {
  const canvas = h('canvas', { width: SAMPLES * 2, height: ROWS, class: 'waterfall', dataset: { testid: 'waterfall', pings: '0' }, role: 'img', 'aria-label': 'Sidescan waterfall: port left, starboard right, newest at the top' });
  const note = h('p', { class: 'note', dataset: { testid: 'waterfall-note' } });
  root.append(canvas, note);
  const ctx = canvas.getContext('2d');
  ctx.fillStyle = '#10161c';
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  let socket = null;
  let pings = 0;

  function row(ping) {
    // Scroll down one row, draw the new ping on top.
    ctx.drawImage(canvas, 0, 0, canvas.width, canvas.height - 1, 0, 1, canvas.width, canvas.height - 1);
    const img = ctx.createImageData(SAMPLES * 2, 1);
    const put = (x, v) => {
      const c = Math.max(0, Math.min(255, v | 0));
      img.data.set([c * 0.85, c * 0.7, c * 0.35, 255], x * 4);
    };
    const resample = (arr, k) => arr[Math.floor((k * arr.length) / SAMPLES)] ?? 0;
    for (let k = 0; k < SAMPLES; k += 1) {
      put(SAMPLES - 1 - k, resample(ping.port ?? [], k));
      put(SAMPLES + k, resample(ping.starboard ?? [], k));
    }
    for (const d of ping.detections ?? []) {
      const k = Math.round((d.range_m / ping.range_m) * SAMPLES);
      const x = d.side === 'port' ? SAMPLES - 1 - k : SAMPLES + k;
      const color = DETECTION_COLOR[d.kind] ?? [255, 255, 255];
      for (let dx = -1; dx <= 1; dx += 1) if (x + dx >= 0 && x + dx < SAMPLES * 2) img.data.set([...color, 255], (x + dx) * 4);
    }
    ctx.putImageData(img, 0, 0);
    pings += 1;
    canvas.dataset.pings = String(pings);
    canvas.dataset.detections = String(Number(canvas.dataset.detections ?? 0) + (ping.detections?.length ?? 0));
  }

  function connect(id) {
    if (socket) {
      socket.onclose = null;
      socket.close();
      socket = null;
    }
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    pings = 0;
    canvas.dataset.pings = '0';
    canvas.dataset.detections = '0';
    if (!api.offers('get', '/api/vehicles/{id}/sonar')) {
      note.textContent = 'Sidescan: not available from this gateway.';
      note.dataset.state = 'unavailable';
      return;
    }
    if (!id) return;
    note.textContent = `Sidescan of ${id}: waiting for pings…`;
    socket = new WebSocket(api.sonarUrl(id));
    socket.onmessage = (event) => {
      try {
        const ping = JSON.parse(event.data);
        if (ping.vehicle_id === id || ping.vehicle_id === undefined) row(ping);
        note.textContent = `Sidescan of ${id}: ${pings} pings`;
      } catch {
        note.textContent = `Sidescan of ${id}: a ping could not be read`;
      }
    };
    socket.onclose = () => {
      note.textContent = `Sidescan of ${id}: stream closed, retrying…`;
      setTimeout(() => fleet.selectedId() === id && connect(id), 2000);
    };
  }

  fleet.on('select', connect);
  return { start: () => connect(fleet.selectedId()) };
}
