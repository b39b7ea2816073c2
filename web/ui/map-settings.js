// The map's own settings panel: the measure tool and its result, an online tile URL the operator
// may give (kept in localStorage), and which base layers this gateway could not offer.
import { h } from '../dom.js';

export function mountMapSettings({ root, mapView, tools }) {
  const measureButton = h('button', { type: 'button', class: 'tool', dataset: { testid: 'measure-tool' }, 'aria-pressed': 'false' }, 'Measure');
  mapView.registerMeasure(measureButton);
  const url = h('input', { id: 'online-tiles', type: 'url', placeholder: 'https://…/{z}/{x}/{y}.png', value: mapView.onlineTiles(), dataset: { testid: 'online-tiles-input' } });
  const use = h('button', { type: 'button', dataset: { testid: 'online-tiles-button' }, onclick: () => mapView.setOnlineTiles(url.value.trim()) }, 'Use');
  const notes = h('ul', { class: 'notes', dataset: { testid: 'map-notes' } });
  root.append(
    h('div', { class: 'button-row' }, measureButton, mapView.measureResult),
    h('div', { class: 'field-row' }, h('label', { for: 'online-tiles' }, 'Online tiles'), url, use),
    notes,
  );
  return {
    refresh() {
      notes.replaceChildren(...mapView.notes().map((n) => h('li', {}, n)));
      url.value = mapView.onlineTiles();
    },
  };
}
