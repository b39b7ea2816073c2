// What the page knows of the fleet, fed only by the gateway's live stream: vehicles, their maps,
// tracks and events, and which vehicle the operator selected. Panels read it and subscribe to it.

export function createFleetState() {
  const vehicles = new Map(); // id -> the gateway's vehicle view
  const maps = new Map(); // id -> FarmMap
  const tracks = new Map(); // id -> [[lat, lon]]
  const listeners = new Map(); // topic -> Set(fn)
  let selected = null;
  let eventSeq = 0;

  function emit(topic, payload) {
    for (const fn of listeners.get(topic) ?? []) fn(payload);
  }

  function upsert(v) {
    vehicles.set(v.id, v);
    emit('vehicle', v);
    if (!selected) select(v.id);
  }

  function select(id) {
    if (id === selected || !vehicles.has(id)) return;
    selected = id;
    emit('select', id);
  }

  return {
    /** Subscribe to `vehicle` (a view), `map` (a FarmMap), `tracks` (id -> points), `event`, `select` (id), `link` (state). */
    on(topic, fn) {
      if (!listeners.has(topic)) listeners.set(topic, new Set());
      listeners.get(topic).add(fn);
    },
    /** One message of the gateway's /api/ws stream. */
    apply(msg) {
      if (msg.type === 'snapshot') {
        for (const [id, points] of Object.entries(msg.tracks ?? {})) tracks.set(id, points);
        (msg.vehicles ?? []).forEach(upsert);
        emit('tracks', tracks);
      } else if (msg.type === 'vehicle') {
        upsert(msg.vehicle);
      } else if (msg.type === 'map') {
        maps.set(msg.map.vehicle_id, msg.map);
        emit('map', msg.map);
      } else if (msg.type === 'event') {
        eventSeq += 1;
        emit('event', { event: msg.event, seq: eventSeq });
      } else {
        emit(msg.type, msg);
      }
    },
    link(state) {
      emit('link', state);
    },
    select,
    selectedId: () => selected,
    selected: () => (selected ? vehicles.get(selected) : null),
    vehicle: (id) => vehicles.get(id),
    vehicles: () => [...vehicles.values()],
    map: (id) => maps.get(id),
    maps: () => [...maps.values()],
    track: (id) => tracks.get(id) ?? [],
  };
}
