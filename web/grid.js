// A metric grid drawn in the browser: the base layer when no map tiles can be had (at sea, offline).

function niceSpacingM(metresPerPixel) {
  const target = metresPerPixel * 120;
  const steps = [1, 2, 5];
  let scale = 1;
  while (scale * 10 < target) scale *= 10;
  while (scale > target) scale /= 10;
  for (const s of steps) if (s * scale >= target / 2) return s * scale;
  return 10 * scale;
}

export function createGridLayer(L) {
  const Grid = L.GridLayer.extend({
    createTile(coords) {
      const size = this.getTileSize();
      const tile = document.createElement('canvas');
      tile.width = size.x;
      tile.height = size.y;
      const ctx = tile.getContext('2d');
      const map = this._map;
      const nwPoint = coords.scaleBy(size);
      const nw = map.unproject(nwPoint, coords.z);
      const se = map.unproject(nwPoint.add(size), coords.z);
      const metresPerDegLat = 111320;
      const metresPerDegLon = 111320 * Math.cos((nw.lat * Math.PI) / 180);
      const metresPerPixel = ((se.lng - nw.lng) * metresPerDegLon) / size.x;
      const spacing = niceSpacingM(metresPerPixel);
      const dLat = spacing / metresPerDegLat;
      const dLon = spacing / metresPerDegLon;
      ctx.strokeStyle = 'rgba(40, 70, 100, 0.25)';
      ctx.fillStyle = 'rgba(40, 70, 100, 0.6)';
      ctx.font = '10px sans-serif';
      ctx.lineWidth = 1;
      for (let lat = Math.ceil(se.lat / dLat) * dLat; lat <= nw.lat; lat += dLat) {
        const y = map.project([lat, nw.lng], coords.z).y - nwPoint.y;
        ctx.beginPath();
        ctx.moveTo(0, y);
        ctx.lineTo(size.x, y);
        ctx.stroke();
      }
      for (let lon = Math.ceil(nw.lng / dLon) * dLon; lon <= se.lng; lon += dLon) {
        const x = map.project([nw.lat, lon], coords.z).x - nwPoint.x;
        ctx.beginPath();
        ctx.moveTo(x, 0);
        ctx.lineTo(x, size.y);
        ctx.stroke();
      }
      ctx.fillText(`${spacing} m grid`, 4, 12);
      return tile;
    },
  });
  return new Grid({ maxZoom: 22 });
}
