// The map and its base layers: the offline metric grid, map tiles served by the gateway, an online
// tile URL the operator gives; the layer control, scale bar, cursor coordinates and measure tool.
import { L } from '../leaflet.js';
import { createGridLayer } from '../grid.js';
import { h } from '../dom.js';
import { formatLatLon, toLocal, greatCircleM, bearingDeg, originFrom } from '../model/geo.js';

const ONLINE_TILES_KEY = 'kelpie.onlineTiles';
/** Where the map opens before any vehicle is seen: Kristineberg, the project's test farm. */
const START_VIEW = { center: [58.2497, 11.4462], zoom: 17 };

export function createMapView({ el, readoutEl, api, tools }) {
  const map = L.map(el, { zoomControl: true, maxZoom: 22, keyboard: true }).setView(START_VIEW.center, START_VIEW.zoom);
  const grid = createGridLayer(L).addTo(map);
  L.control.scale({ metric: true, imperial: false, position: 'bottomright' }).addTo(map);
  const layers = L.control.layers({ 'Metric grid (offline)': grid }, {}, { position: 'topright', collapsed: false }).addTo(map);
  const notes = [];
  let origin = null;
  let originSource = '';

  // Map tiles from the gateway's MBTiles/PMTiles file (`gateway --tiles FILE`), when it has one.
  async function addGatewayTiles() {
    if (!api.offers('get', '/api/tiles')) {
      notes.push('Map tiles: not available from this gateway (grid only)');
      return;
    }
    const res = await api.tiles();
    if (!res.ok || !res.body?.url) {
      notes.push('Map tiles: the gateway has no tile file');
      return;
    }
    const t = res.body;
    const layer = L.tileLayer(t.url, {
      minZoom: 0, maxZoom: 22, maxNativeZoom: t.maxzoom ?? 19, minNativeZoom: t.minzoom ?? 0,
      attribution: t.attribution ?? '', bounds: t.bounds ? [[t.bounds[1], t.bounds[0]], [t.bounds[3], t.bounds[2]]] : undefined,
    });
    layers.addBaseLayer(layer, `Gateway map${t.name ? `: ${t.name}` : ''}`);
  }

  let online = null;
  function setOnlineTiles(url) {
    if (online) {
      layers.removeLayer(online);
      map.removeLayer(online);
      online = null;
    }
    if (!url) {
      localStorage.removeItem(ONLINE_TILES_KEY);
      return;
    }
    localStorage.setItem(ONLINE_TILES_KEY, url);
    online = L.tileLayer(url, { maxZoom: 22, maxNativeZoom: 19 });
    layers.addBaseLayer(online, 'Online tiles');
    map.removeLayer(grid);
    online.addTo(map);
  }
  const given = new URLSearchParams(window.location.search).get('tiles') ?? localStorage.getItem(ONLINE_TILES_KEY);

  // Cursor coordinates: degrees and metres north/east of the farm origin when one is known.
  map.on('mousemove', (e) => {
    const { lat, lng } = e.latlng;
    let local = 'local N/E: no farm origin known yet';
    if (origin) {
      const p = toLocal(origin, lat, lng);
      local = `N ${p.north_m.toFixed(1)} m, E ${p.east_m.toFixed(1)} m of the ${originSource}`;
    }
    readoutEl.textContent = `${formatLatLon(lat, lng)} · ${local}`;
    readoutEl.dataset.lat = lat.toFixed(7);
    readoutEl.dataset.lon = lng.toFixed(7);
  });

  // The measure tool: two clicks, the distance and bearing between them.
  const measureLayer = L.layerGroup().addTo(map);
  let measureFrom = null;
  const measureResult = h('output', { class: 'measure-result', dataset: { testid: 'measure-result' }, 'aria-live': 'polite' });
  const measureTool = {
    start() {
      measureLayer.clearLayers();
      measureFrom = null;
      measureResult.textContent = 'Click the first point';
      el.classList.add('tool-active');
    },
    stop() {
      measureFrom = null;
      el.classList.remove('tool-active');
    },
    click(latlng) {
      if (!measureFrom) {
        measureFrom = latlng;
        measureLayer.clearLayers();
        L.circleMarker(latlng, { radius: 4, color: '#222', className: 'measure-point' }).addTo(measureLayer);
        measureResult.textContent = 'Click the second point';
        return true;
      }
      const a = { lat: measureFrom.lat, lon: measureFrom.lng };
      const b = { lat: latlng.lat, lon: latlng.lng };
      const d = greatCircleM(a, b);
      const brg = bearingDeg(a, b);
      L.polyline([measureFrom, latlng], { color: '#222', dashArray: '6 4', weight: 2, className: 'measure-line' }).addTo(measureLayer);
      L.circleMarker(latlng, { radius: 4, color: '#222', className: 'measure-point' }).addTo(measureLayer);
      measureResult.textContent = `${d.toFixed(1)} m, bearing ${brg.toFixed(1)}°`;
      measureResult.dataset.distanceM = d.toFixed(2);
      measureResult.dataset.bearingDeg = brg.toFixed(2);
      measureFrom = null;
      return true;
    },
  };

  return {
    map,
    async start() {
      await addGatewayTiles();
      if (given) setOnlineTiles(given);
    },
    notes: () => notes,
    measureResult,
    /** The measure tool, started and stopped by `button`. */
    registerMeasure(button) {
      tools.register('measure', { ...measureTool, button });
    },
    setOnlineTiles,
    onlineTiles: () => online?._url ?? '',
    /** The farm origin for the cursor's local coordinates, and what it is (for the readout). */
    setOrigin(o, source) {
      origin = o;
      originSource = source;
    },
    origin: () => origin,
    /**
     * Take the farm origin from the fleet: a vehicle's `origin` when the gateway gives it, else
     * inverted from a mapped buoy or line end (which carry both degrees and local metres).
     */
    followOrigin(fleet) {
      fleet.on('vehicle', (v) => {
        if (originSource !== 'farm origin' && Number.isFinite(v.origin?.lat)) {
          origin = { lat: v.origin.lat, lon: v.origin.lon };
          originSource = 'farm origin';
        }
      });
      fleet.on('map', (m) => {
        if (origin) return;
        const p = m.buoys?.[0] ?? m.lines?.[0]?.start;
        if (p && Number.isFinite(p.north_m)) {
          origin = originFrom(p.lat, p.lon, p.north_m, p.east_m);
          originSource = 'farm origin';
        }
      });
    },
  };
}
