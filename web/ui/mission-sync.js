// Upload, sync and replace: sends the planner's plan to the selected vehicle, shows whether the
// vehicle runs exactly it (revision and hash from its mission status), and before replacing a
// running plan shows what changes and asks. The vehicle's answer decides; it is shown as given.
import { h } from '../dom.js';
import { planHash } from '../model/plan-hash.js';
import { syncState, shortHash, isUnderWay } from '../model/mission-status.js';
import { diffPlans, describeDiff } from '../model/plan-diff.js';
import { fromMissionJson, reasonOf } from '../model/plan.js';

const SYNC_TEXT = {
  same: 'The vehicle runs this plan.',
  differs: 'The vehicle\'s plan differs from this one.',
  none: 'The vehicle has no plan.',
  unknown: 'Cannot compare: this browser cannot compute the plan hash here.',
  empty: 'This page has no complete plan to compare.',
};

/** The vehicle's current plan from its stored revisions, or null. */
async function vehiclePlan(api, v) {
  if (!v?.mission?.hash) return null;
  const res = await api.missions(v.id);
  if (!res.ok || !Array.isArray(res.body)) return null;
  const record = [...res.body].reverse().find((r) => r.hash === v.mission.hash);
  return record?.plan ?? null;
}

function describeReplacement(before, after) {
  if (!before) return 'The vehicle\'s running plan is not known to this gateway; it will be replaced whole.';
  const a = fromMissionJson(before);
  const b = fromMissionJson(after);
  if (a && b) return `Waypoints: ${describeDiff(diffPlans(a, b))}.`;
  if (before.inspection && after.inspection) return 'The inspection is replaced by another inspection.';
  return `The ${before.inspection ? 'inspection' : 'waypoint plan'} ${before.plan_id} is replaced by the ${after.inspection ? 'inspection' : 'waypoint plan'} ${after.plan_id}.`;
}

export function mountMissionSync({ root, fleet, api, session, confirm, planner, onDone }) {
  const vehicleLine = h('p', { dataset: { testid: 'sync-vehicle-plan' } });
  const pageLine = h('p', { dataset: { testid: 'sync-page-plan' } });
  const state = h('p', { class: 'sync-state', dataset: { testid: 'sync-state' }, role: 'status' });
  const upload = h('button', { type: 'button', class: 'primary', dataset: { testid: 'upload-button' }, onclick: () => send() }, 'Upload');
  const loadButton = h('button', { type: 'button', dataset: { testid: 'load-vehicle-plan-button' }, onclick: () => loadVehicles() }, 'Load the vehicle\'s plan');
  const result = h('output', { class: 'upload-result', dataset: { testid: 'upload-result' }, 'aria-live': 'polite' });
  root.append(vehicleLine, pageLine, state, h('div', { class: 'button-row' }, upload, loadButton), result);
  let pageHash = null;
  let hashSeq = 0;

  async function refreshHash() {
    const seq = ++hashSeq;
    const json = planner.active().draftJson();
    const hash = json ? await planHash(json) : null;
    if (seq !== hashSeq) return;
    pageHash = json ? hash : undefined;
    render();
  }

  function render() {
    const v = fleet.selected();
    const m = v?.mission;
    vehicleLine.textContent = v
      ? (m?.plan_id ? `${v.id}: ${m.plan_id}, revision ${m.revision}, hash ${shortHash(m.hash)}, ${m.state}` : `${v.id}: no plan`)
      : 'No vehicle selected.';
    pageLine.textContent = pageHash ? `This page: hash ${shortHash(pageHash)}` : 'This page: no complete plan';
    const s = pageHash === undefined && m?.hash ? 'empty' : syncState(pageHash, m);
    state.textContent = SYNC_TEXT[s];
    state.dataset.state = s;
    const signedIn = session.signedIn();
    upload.disabled = !signedIn || !v?.online;
    upload.textContent = isUnderWay(m) ? `Replace ${v.id}'s running plan` : `Upload to ${v?.id ?? 'vehicle'}`;
    loadButton.disabled = !m?.hash;
  }

  function show(outcome, text) {
    result.textContent = text;
    result.dataset.outcome = outcome;
  }

  async function send() {
    const v = fleet.selected();
    const editor = planner.active();
    if (!v) return;
    const json = editor.missionJson();
    if (!json) {
      show('invalid', 'Not uploaded: fix the plan first.');
      return;
    }
    if (isUnderWay(v.mission)) {
      const before = await vehiclePlan(api, v);
      const summary = h('p', { dataset: { testid: 'replace-summary' } }, describeReplacement(before, json));
      const ok = await confirm({
        title: `Replace ${v.id}'s running plan?`,
        body: [summary, h('p', {}, 'The vehicle decides: it keeps its plan if it refuses the new one.')],
        confirm: 'Replace',
      });
      if (!ok) {
        show('cancelled', 'Not uploaded.');
        return;
      }
    }
    show('pending', `Uploading to ${v.id}…`);
    const res = await api.putMission(v.id, json);
    if (res.ok) {
      const r = res.body;
      if (r.accepted) {
        editor.clearErrors();
        show('accepted', `${v.id} accepted ${r.plan_id}: revision ${r.revision}, hash ${shortHash(r.hash)}`);
      } else {
        show('rejected', `${v.id} rejected ${r.plan_id}: ${r.reason ?? 'no reason given'}; it keeps revision ${r.revision}`);
      }
    } else if (res.status === 422) {
      const reason = reasonOf(res.error, res.field);
      editor.showError(res.field, reason);
      show('invalid', `Not uploaded: ${res.field ? `${res.field}: ` : ''}${reason}`);
    } else if (res.status === 504) {
      show('timeout', `No answer from ${v.id} (504): it may or may not have the plan; see its status.`);
    } else if (res.status === 401) {
      show('unauthorized', 'Refused: sign in with the operator token.');
    } else {
      show('error', `Not uploaded: ${res.error}`);
    }
    onDone?.();
  }

  async function loadVehicles() {
    const v = fleet.selected();
    const plan = await vehiclePlan(api, v);
    if (!plan) {
      show('error', `${v?.id ?? 'The vehicle'}'s plan is not in this gateway's store.`);
      return;
    }
    planner.load(plan);
    show('loaded', `Loaded ${plan.plan_id} from ${v.id}.`);
  }

  fleet.on('select', () => {
    render();
    refreshHash();
  });
  fleet.on('vehicle', (v) => {
    if (v.id === fleet.selectedId()) render();
  });
  session.onChange(render);
  render();
  return { planChanged: refreshHash };
}
