// The page's one way out to the gateway: every HTTP request goes through here, with the operator's
// token (and name) on requests that change anything. Answers are {ok, status, body, error, field}.
import { canonicalPlanJson } from './model/plan-hash.js';

/** Where the OpenAPI document lists what this gateway offers. */
const OPENAPI_PATH = '/api/openapi.json';

export function createApi({ session }) {
  let paths = null;

  async function request(method, path, body) {
    const headers = {};
    if (body !== undefined) headers['Content-Type'] = 'application/json';
    if (method !== 'GET') {
      const token = session.token();
      if (token) headers.Authorization = `Bearer ${token}`;
      if (session.operator()) headers['X-Kelpie-Operator'] = session.operator();
    }
    let res;
    try {
      res = await fetch(path, { method, headers, body: body === undefined ? undefined : (typeof body === 'string' ? body : JSON.stringify(body)) });
    } catch {
      return { ok: false, status: 0, body: null, error: 'the gateway cannot be reached', field: null };
    }
    let json = null;
    try {
      json = await res.json();
    } catch {
      // an empty or non-JSON answer
    }
    if (res.status === 401) session.refused();
    if (!res.ok) {
      return { ok: false, status: res.status, body: json, error: json?.error ?? `HTTP ${res.status}`, field: json?.field ?? null };
    }
    return { ok: true, status: res.status, body: json, error: null, field: null };
  }

  const vehicle = (id) => `/api/vehicles/${encodeURIComponent(id)}`;

  return {
    /** Load the list of endpoints this gateway has, so the page never asks for one it lacks. */
    async discover() {
      const res = await request('GET', OPENAPI_PATH);
      paths = res.ok && res.body?.paths ? res.body.paths : {};
    },
    /** Whether the gateway offers `method` on `path` (an OpenAPI template such as `/api/plans/preview`). */
    offers(method, path) {
      return Boolean(paths?.[path]?.[method.toLowerCase()]);
    },
    command: (id, command) => request('POST', `${vehicle(id)}/commands`, { command }),
    /** The plan is sent in the vehicle's canonical form, so its hash is the page's. */
    putMission: (id, plan) => request('PUT', `${vehicle(id)}/mission`, canonicalPlanJson(plan)),
    missions: (id) => request('GET', `${vehicle(id)}/missions`),
    farm: (id) => request('GET', `${vehicle(id)}/farm`),
    events: (after) => request('GET', `/api/events?after=${after}&limit=5000`),
    // Endpoints the page is designed against and uses only when `offers` says so.
    previewPlan: (plan, vehicleId) => request('POST', `/api/plans/preview${vehicleId ? `?vehicle=${encodeURIComponent(vehicleId)}` : ''}`, canonicalPlanJson(plan)),
    tiles: () => request('GET', '/api/tiles'),
    previewFleetInspection: (body) => request('POST', '/api/fleet-inspections/preview', body),
    createFleetInspection: (body) => request('POST', '/api/fleet-inspections', body),
    fleetInspection: (id) => request('GET', `/api/fleet-inspections/${encodeURIComponent(id)}`),
    fleetCommand: (id, command) => request('POST', `/api/fleet-inspections/${encodeURIComponent(id)}/commands`, { command }),
    inspectionReports: () => request('GET', '/api/inspection-reports'),
    inspectionReport: (id) => request('GET', `/api/fleet-inspections/${encodeURIComponent(id)}/report`),
    inspectionReportGeojson: (id) => request('GET', `/api/fleet-inspections/${encodeURIComponent(id)}/report.geojson`),
    farmVisits: (id) => request('GET', `${vehicle(id)}/farm/visits`),
    detections: (id) => request('GET', `${vehicle(id)}/detections`),
    limits: (id) => request('GET', `${vehicle(id)}/limits`),
    sonarUrl(id) {
      const proto = window.location.protocol === 'https:' ? 'wss' : 'ws';
      return `${proto}://${window.location.host}${vehicle(id)}/sonar`;
    },
  };
}
