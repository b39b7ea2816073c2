// A metric grid drawn in the browser: the base layer when no map tiles can be had (at sea, offline).
// Lines lie at whole multiples of a "nice" spacing (1, 2 or 5 x 10^n m) chosen per zoom level, measured
// at a reference latitude fixed when the layer is added, so tiles drawn at different times line up.

const EARTH_CIRCUMFERENCE_M = 40075016.686;
const METRES_PER_DEG_LAT = 111320;
/** Aim for grid lines about this many pixels apart. */
const TARGET_SPACING_PX = 100;

export function niceSpacingM(metresPerPixel) {
  const target = metresPerPixel * TARGET_SPACING_PX;
  const decade = 10 ** Math.floor(Math.log10(target));
  for (const step of [1, 2, 5, 10]) if (step * decade >= target) return step * decade;
  return 10 * decade;
}

export function createGridLayer(L) {
  const Grid = L.GridLayer.extend({
    onAdd(map) {
      this._refLat = map.getCenter().lat;
      L.GridLayer.prototype.onAdd.call(this, map);
    },
    createTile(coords) {
      const size = this.getTileSize();
      const tile = document.createElement('canvas');
      tile.width = size.x;
      tile.height = size.y;
      const ctx = tile.getContext('2d');
      const map = this._map;
      const cosLat = Math.cos((this._refLat * Math.PI) / 180);
      const metresPerPixel = (EARTH_CIRCUMFERENCE_M * cosLat) / (size.x * 2 ** coords.z);
      const spacing = niceSpacingM(metresPerPixel);
      const dLat = spacing / METRES_PER_DEG_LAT;
      const dLon = spacing / (METRES_PER_DEG_LAT * cosLat);
      const nwPoint = coords.scaleBy(size);
      const nw = map.unproject(nwPoint, coords.z);
      const se = map.unproject(nwPoint.add(size), coords.z);
      ctx.strokeStyle = 'rgba(40, 70, 100, 0.28)';
      ctx.lineWidth = 1;
      for (let lat = Math.ceil(se.lat / dLat) * dLat; lat <= nw.lat; lat += dLat) {
        const y = Math.round(map.project([lat, nw.lng], coords.z).y - nwPoint.y) + 0.5;
        ctx.beginPath();
        ctx.moveTo(0, y);
        ctx.lineTo(size.x, y);
        ctx.stroke();
      }
      for (let lon = Math.ceil(nw.lng / dLon) * dLon; lon <= se.lng; lon += dLon) {
        const x = Math.round(map.project([nw.lat, lon], coords.z).x - nwPoint.x) + 0.5;
        ctx.beginPath();
        ctx.moveTo(x, 0);
        ctx.lineTo(x, size.y);
        ctx.stroke();
      }
      return tile;
    },
  });
  return new Grid({ maxZoom: 22 });
}
