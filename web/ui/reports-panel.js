// Reports: the visits whose inspection report the gateway keeps (`/api/inspection-reports`), newest
// first, each linking to its printable page (`report.html?id=...`). Read on start, on Refresh, and
// when a fleet inspection the page follows ends (its report is kept a moment after).
import { h } from '../dom.js';
import { summaryLine } from '../model/inspection-report.js';

/** After a run ends, how often and how many times the list is read again until its report is there. */
const EXPECT_RETRY_MS = 1500;
const EXPECT_TRIES = 8;

export function mountReports({ root, api }) {
  const note = h('p', { class: 'note', dataset: { testid: 'reports-note' }, 'aria-live': 'polite' });
  const list = h('ul', { class: 'report-list', dataset: { testid: 'report-list' } });
  const refreshButton = h('button', { type: 'button', dataset: { testid: 'reports-refresh' }, onclick: () => refresh() }, 'Refresh');
  root.append(h('div', { class: 'button-row' }, refreshButton), note, list);

  /** Read the list; answers the ids shown. */
  async function refresh() {
    if (!api.offers('get', '/api/inspection-reports')) {
      note.textContent = 'This gateway keeps no inspection reports.';
      refreshButton.disabled = true;
      return [];
    }
    const res = await api.inspectionReports();
    if (!res.ok || !Array.isArray(res.body)) {
      note.textContent = `Reports cannot be read: ${res.error ?? 'not a list'}`;
      return [];
    }
    note.textContent = res.body.length ? '' : 'No visit has ended yet: a fleet inspection\u2019s report is kept when it completes or is stopped.';
    list.replaceChildren(...res.body.map((s) => h('li', { dataset: { testid: `report-entry-${s.id}` } },
      h('a', { href: `report.html?id=${encodeURIComponent(s.id)}`, target: '_blank', rel: 'noopener', dataset: { testid: `report-link-${s.id}` } },
        s.id, h('span', { class: 'visually-hidden' }, ' (opens in a new tab)')),
      h('span', { class: 'report-summary-line' }, ` ${summaryLine(s)}`))));
    return res.body.map((s) => s.id);
  }

  /** Read the list until visit `id` is in it (its report is kept just after the run ends). */
  async function expect(id) {
    for (let i = 0; i < EXPECT_TRIES; i += 1) {
      if ((await refresh()).includes(id)) return true;
      await new Promise((r) => setTimeout(r, EXPECT_RETRY_MS));
    }
    return false;
  }

  return { start: refresh, refresh, expect };
}
