// Events as the operator reads them: the gateway's audit trail and the vehicles' own events in
// one shape, newest first, filtered by vehicle and severity. Pure.

export const SEVERITIES = ['info', 'warning', 'error', 'critical'];

const AUDIT_SEVERITY = {
  accepted: 'info',
  rejected: 'warning',
  invalid: 'warning',
  unauthorized: 'warning',
  offline: 'warning',
  unknown_vehicle: 'warning',
  timeout: 'error',
  link_error: 'error',
  bad_answer: 'error',
};

/** An audit entry ({id, time_unix_s, gateway, who, vehicle_id, action, outcome, effect}) as an event. */
export function fromAudit(entry) {
  const effect = entry.effect ? `: ${entry.effect}` : '';
  return {
    key: `audit-${entry.id}`,
    source: 'audit',
    time_unix_s: entry.time_unix_s,
    vehicle_id: entry.vehicle_id || '',
    severity: AUDIT_SEVERITY[entry.outcome] ?? 'info',
    text: `${entry.who}@${entry.gateway} ${entry.action} ${entry.outcome}${effect}`,
  };
}

/** A vehicle event ({vehicle_id, time_unix_s, severity, category, text}) as an event. */
export function fromVehicle(event, seq) {
  return {
    key: `vehicle-${event.vehicle_id}-${event.time_unix_s}-${seq}`,
    source: 'vehicle',
    time_unix_s: event.time_unix_s,
    vehicle_id: event.vehicle_id,
    severity: SEVERITIES.includes(event.severity) ? event.severity : 'info',
    text: `${event.category}: ${event.text}`,
  };
}

/** Events of `vehicle` (all when empty) at `minSeverity` or worse, newest first. */
export function filterEvents(events, { vehicle = '', minSeverity = 'info' } = {}) {
  const floor = SEVERITIES.indexOf(minSeverity);
  return events
    .filter((e) => (!vehicle || e.vehicle_id === vehicle) && SEVERITIES.indexOf(e.severity) >= floor)
    .sort((a, b) => b.time_unix_s - a.time_unix_s);
}
