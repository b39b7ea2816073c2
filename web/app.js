// Kelpie's shore-station page, composed: the fleet stream feeds the fleet state; panels and map
// layers read it; every request goes out through the one API module. Nothing else lives here.
import { createSession, mountSignIn } from './ui/sign-in.js';
import { createApi } from './api.js';
import { connectFleet } from './fleet-stream.js';
import { createFleetState } from './fleet-state.js';
import { createMapTools } from './ui/map-tools.js';
import { createMapView } from './ui/map-view.js';
import { createFleetLayer } from './ui/fleet-layer.js';
import { createVehiclePlansLayer } from './ui/vehicle-plans-layer.js';
import { mountFleetPanel } from './ui/fleet-panel.js';
import { createConfirm } from './ui/dialog.js';
import { mountCommands } from './ui/commands-panel.js';
import { mountPlanEditor } from './ui/plan-editor.js';
import { mountFarmEditor } from './ui/farm-editor.js';
import { mountPlanner } from './ui/planner.js';
import { mountFleetInspection } from './ui/fleet-inspection.js';
import { mountReports } from './ui/reports-panel.js';
import { mountMissionSync } from './ui/mission-sync.js';
import { mountFarmLayers } from './ui/farm-layers.js';
import { mountPlots } from './ui/plots.js';
import { mountWaterfall } from './ui/waterfall.js';
import { mountEvents } from './ui/events-panel.js';
import { installShortcuts } from './ui/shortcuts.js';
import { mountMapSettings } from './ui/map-settings.js';

const $ = (id) => document.getElementById(id);

const session = createSession();
const api = createApi({ session });
const fleet = createFleetState();
const tools = createMapTools();
const confirm = createConfirm($('confirm-dialog'));

mountSignIn($('sign-in'), session);
const mapView = createMapView({ el: $('map'), readoutEl: $('cursor-readout'), api, tools });
const { map } = mapView;
tools.attach(map);
mapView.followOrigin(fleet);
createFleetLayer({ map, fleet });
createVehiclePlansLayer({ map, fleet, api });
mountFleetPanel({ listEl: $('vehicle-list'), statusEl: $('vehicle-status'), fleet });
const events = mountEvents({ root: $('events'), fleet, api });
mountCommands({ root: $('commands'), fleet, api, session, confirm, onDone: () => events.refresh() });

let sync = null;
const planChanged = () => sync?.planChanged();
const editors = {
  waypoints: mountPlanEditor({ root: $('plan-editor'), map, fleet, api, tools, onChange: planChanged }),
  inspection: mountFarmEditor({ root: $('farm-editor'), map, fleet, api, tools, onChange: planChanged }),
};
const planner = mountPlanner({ tabsEl: $('planner-tabs'), panes: { waypoints: $('plan-editor'), inspection: $('farm-editor') }, editors, onChange: planChanged });
sync = mountMissionSync({ root: $('mission-sync'), fleet, api, session, confirm, planner, onDone: () => events.refresh() });
installShortcuts({ planner, tools });
const reports = mountReports({ root: $('reports'), api });
mountFleetInspection({ root: $('fleet-inspection'), fleet, api, confirm, inspection: editors.inspection, onDone: () => events.refresh(), onEnded: (id) => reports.expect(id) });
const farmLayers = mountFarmLayers({ root: $('farm-layers'), map, fleet, api });
mountPlots({ root: $('plots'), fleet });
const waterfall = mountWaterfall({ root: $('waterfall'), fleet, api });
const mapSettings = mountMapSettings({ root: $('map-settings'), mapView, tools });

await api.discover();
await mapView.start();
mapSettings.refresh();
reports.start();
connectFleet({
  onStatus(state) {
    const el = $('link-status');
    el.dataset.state = state;
    el.textContent = state === 'open' ? 'live' : state === 'closed' ? 'disconnected, retrying…' : 'connecting…';
  },
  onMessage(msg) {
    const first = msg.type === 'snapshot';
    fleet.apply(msg);
    if (first) {
      farmLayers.start();
      waterfall.start();
    }
  },
});
events.start();
planChanged();

window.kelpie = { map, fleet };
