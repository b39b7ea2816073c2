// The printable report of one visit (`report.html?id=ID`): the visit, its summary figures, a map of
// its GeoJSON with a legend, and tables per line side, per line, of buoy changes and of the
// vehicles' plans. Reads the gateway through the one API module (GETs only, no token needed);
// its words and marks come from `model/inspection-report.js`.
import { L } from '../leaflet.js';
import { h, fmt } from '../dom.js';
import { createApi } from '../api.js';
import { createGridLayer } from '../grid.js';
import {
  reportIdFrom, fmtDateTime, fmtLatLon, summaryFigures, sideRows, lineRows, buoyChangeRows,
  missingPriorRows, vehicleRows, errorText, featureStyle, featureLabel, drawOrder, LEGEND,
} from '../model/inspection-report.js';

const $ = (id) => document.getElementById(id);
/** The report page sends nothing that needs the operator's token. */
const readOnly = { token: () => null, operator: () => null, refused() {} };
const api = createApi({ session: readOnly });

const reportHref = (id) => `report.html?id=${encodeURIComponent(id)}`;

/** A table with a caption, column headers and the first cell of each row as its row header. */
function table({ caption, columns, rows, testid }) {
  return h('table', { class: 'report-table', dataset: { testid } },
    h('caption', {}, caption),
    h('thead', {}, h('tr', {}, ...columns.map((c) => h('th', { scope: 'col' }, c)))),
    h('tbody', {}, ...rows.map((r) => h('tr', { dataset: r.dataset ?? {} },
      h('th', { scope: 'row' }, r.cells[0]), ...r.cells.slice(1).map((c) => h('td', {}, c))))));
}

/** Several stretches in one cell, one a line. */
const lines = (items) => items.flatMap((s, i) => (i ? [h('br'), s] : [s]));

function fail(text) {
  const main = $('report');
  main.dataset.state = 'error';
  const status = $('report-status');
  status.setAttribute('role', 'alert');
  status.classList.add('report-error');
  status.textContent = text;
}

function showVisit(report) {
  const facts = [
    ['Visit', report.id],
    ['Farm centre', fmtLatLon(report.farm.center_lat, report.farm.center_lon)],
    ['Farm', `${report.farm.lines} lines of ${fmt(report.farm.line_length_m, 1, 'm')}, ${fmt(report.farm.spacing_m, 1, 'm')} apart, `
      + `${report.farm.buoys_per_line} buoys a line, heading ${fmt(report.farm.heading_deg, 1)}°`],
    ['State', report.kept ? report.state : `${report.state} (made now, not kept: the visit has not ended)`],
    ['Made', fmtDateTime(report.made_unix_s)],
    ['Compared with', report.previous_visit
      ? h('a', { href: reportHref(report.previous_visit), dataset: { testid: 'report-previous' } }, `visit ${report.previous_visit}`)
      : 'no previous visit of this farm'],
  ];
  $('report-visit').replaceChildren(...facts.flatMap(([k, v]) => [h('dt', {}, k), h('dd', {}, v)]));
  $('report-title').textContent = report.id;
  document.title = `Inspection report ${report.id} – Kelpie`;
}

function showSummary(report) {
  $('report-summary').replaceChildren(...summaryFigures(report).flatMap((f) => [
    h('dt', {}, f.label), h('dd', { dataset: { testid: `summary-${f.key}` } }, f.value)]));
}

function showTables(report) {
  $('report-sides').replaceChildren(table({
    caption: 'Each side of each line: the share inspected (gaps under 3 m closed), the share where the rope was detected, and each stretch not inspected, metres from the line\u2019s start.',
    columns: ['Line and side', 'Inspected', 'Rope seen', 'Uncovered stretches', 'Vehicles'],
    testid: 'report-sides-table',
    rows: sideRows(report).map((r) => ({
      dataset: { line: String(r.line), side: r.side },
      cells: [`Line ${r.line} ${r.side}`, r.inspected, r.seen, h('span', {}, ...lines(r.uncovered)), r.vehicles],
    })),
  }));
  $('report-ropes').replaceChildren(table({
    caption: 'Each line\u2019s rope: inspected on both sides, its largest bow from straight, whether it sags, and stretches where neither side saw it.',
    columns: ['Line', 'Length', 'Inspected', 'Bow', 'Sagging', 'Rope not seen'],
    testid: 'report-ropes-table',
    rows: lineRows(report).map((r) => ({
      dataset: { line: String(r.line) },
      cells: [`Line ${r.line}`, r.length, r.inspected, r.bow, r.sagging, h('span', {}, ...lines(r.ropeNotSeen))],
    })),
  }));

  const changes = buoyChangeRows(report);
  const missing = missingPriorRows(report);
  const buoys = [];
  if (!report.previous_visit) {
    buoys.push(h('p', { class: 'note' }, 'No previous visit of this farm to compare the buoys with.'));
  } else if (!changes.length) {
    buoys.push(h('p', { class: 'note', dataset: { testid: 'report-no-changes' } }, `No buoy moved, was removed or is new since visit ${report.previous_visit}.`));
  } else {
    buoys.push(table({
      caption: `Buoys changed since visit ${report.previous_visit} (moves with the maps\u2019 common shift taken off; ± one standard deviation).`,
      columns: ['Change', 'Buoy', 'Previous visit\u2019s buoy', 'Detail'],
      testid: 'report-changes-table',
      rows: changes.map((r) => ({ dataset: { status: r.status }, cells: [r.status, r.buoy, r.previous, r.text] })),
    }));
  }
  if (missing.length) {
    buoys.push(table({
      caption: 'Buoys of the prior the visit did not find.',
      columns: ['Line', 'Buoy of the line', 'Where the prior put it'],
      testid: 'report-missing-table',
      rows: missing.map((r) => ({ cells: [`Line ${r.line}`, String(r.index), r.where] })),
    }));
  } else {
    buoys.push(h('p', { class: 'note', dataset: { testid: 'report-none-missing' } }, 'Every buoy of the prior was found.'));
  }
  $('report-buoys').replaceChildren(...buoys);

  const vehicles = vehicleRows(report);
  $('report-vehicles').replaceChildren(...(vehicles.length ? vehicles.map((v) => h('div', { class: 'report-vehicle', dataset: { testid: `report-vehicle-${v.id}` } },
    h('h3', {}, v.id),
    h('p', { class: 'note' }, `From ${v.from} to ${v.to}.`, v.lost ? ' ' : '', v.lost ? h('strong', { class: 'report-lost' }, `Given up: ${v.lost}.`) : ''),
    v.plans.length
      ? table({
        caption: `Plan revisions ${v.id} flew.`,
        columns: ['Plan', 'Revision', 'Accepted', 'Issued by', 'Lines'],
        testid: `report-plans-${v.id}`,
        rows: v.plans.map((p) => ({ cells: [p.plan_id, p.revision, p.accepted, p.issued_by, p.lines] })),
      })
      : h('p', { class: 'note' }, 'No plan accepted.')))
    : [h('p', { class: 'note' }, 'No vehicle took part.')]));
}

/** A small SVG of a legend entry's mark. */
function legendMark(style) {
  const ns = 'http://www.w3.org/2000/svg';
  const svg = document.createElementNS(ns, 'svg');
  svg.setAttribute('width', '28');
  svg.setAttribute('height', '18');
  svg.setAttribute('aria-hidden', 'true');
  const el = document.createElementNS(ns, style.shape === 'circle' ? 'circle' : 'line');
  if (style.shape === 'circle') {
    el.setAttribute('cx', '14');
    el.setAttribute('cy', '9');
    el.setAttribute('r', String(Math.min(style.radius, 7)));
    el.setAttribute('fill', style.fillOpacity ? style.fillColor : 'none');
  } else {
    for (const [k, v] of Object.entries({ x1: 2, y1: 9, x2: 26, y2: 9 })) el.setAttribute(k, String(v));
    el.setAttribute('stroke-opacity', String(style.opacity ?? 1));
  }
  el.setAttribute('stroke', style.color);
  el.setAttribute('stroke-width', String(Math.min(style.weight, 8)));
  if (style.dashArray) el.setAttribute('stroke-dasharray', style.dashArray);
  svg.append(el);
  return svg;
}

function showMap(report, geojson) {
  $('report-legend').replaceChildren(...LEGEND.map((l) => h('li', {}, legendMark(featureStyle(l.properties)), ` ${l.label}`)));
  const map = L.map($('report-map'), { zoomSnap: 0.25, attributionControl: false });
  createGridLayer(L).addTo(map);
  L.control.scale({ imperial: false }).addTo(map);
  const features = drawOrder(geojson?.features ?? []);
  const layer = L.geoJSON({ type: 'FeatureCollection', features }, {
    pointToLayer: (f, latlng) => L.circleMarker(latlng, featureStyle(f.properties)),
    style: (f) => featureStyle(f.properties),
    onEachFeature: (f, l) => l.bindTooltip(featureLabel(f.properties)),
  }).addTo(map);
  // Each line named at its start, where the tables' metres count from.
  for (const f of features.filter((x) => x.properties?.kind === 'line')) {
    const [lon, lat] = f.geometry.coordinates[0];
    L.marker([lat, lon], {
      icon: L.divIcon({ className: 'report-line-label-icon', html: `<span class="report-line-label">Line ${f.properties.line}</span>`, iconSize: null }),
      interactive: false, keyboard: false,
    }).addTo(map);
  }
  const el = $('report-map');
  el.dataset.buoys = String(features.filter((f) => f.properties?.kind === 'buoy').length);
  el.dataset.features = String(features.length);
  const fit = () => {
    map.invalidateSize();
    const bounds = layer.getBounds();
    if (bounds.isValid()) map.fitBounds(bounds, { padding: [24, 24], maxZoom: 21, animate: false });
    else map.setView([report.farm.center_lat, report.farm.center_lon], 18, { animate: false });
  };
  fit();
  // The printed map is sized for paper: fit it again when the page is laid out for printing.
  window.addEventListener('beforeprint', fit);
  window.addEventListener('afterprint', fit);
  window.matchMedia('print').addEventListener?.('change', fit);
  return map;
}

async function main() {
  $('report-print').addEventListener('click', () => window.print());
  const id = reportIdFrom(window.location.search);
  if (!id) {
    fail('No visit given: open this page as report.html?id=ID (the Reports list on the shore station links each visit).');
    return;
  }
  $('report-title').textContent = id;
  await api.discover();
  if (!api.offers('get', '/api/fleet-inspections/{id}/report')) {
    fail('This gateway makes no inspection reports.');
    return;
  }
  const [res, geo] = await Promise.all([
    api.inspectionReport(id),
    api.offers('get', '/api/fleet-inspections/{id}/report.geojson') ? api.inspectionReportGeojson(id) : Promise.resolve(null),
  ]);
  if (!res.ok) {
    fail(errorText(res.status, res.error));
    return;
  }
  const report = res.body;
  showVisit(report);
  showSummary(report);
  showTables(report);
  $('report-body').hidden = false;
  const status = $('report-status');
  status.textContent = geo?.ok ? '' : `The map cannot be shown: ${geo ? geo.error : 'this gateway serves no report GeoJSON'}.`;
  status.hidden = geo?.ok;
  showMap(report, geo?.ok ? geo.body : null);
  $('report').dataset.state = 'shown';
  window.kelpieReport = { report };
}

main().catch((e) => fail(`The report cannot be shown: ${e.message}`));
