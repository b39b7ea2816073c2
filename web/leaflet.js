// Leaflet as the page's modules see it. Leaflet and Leaflet-Geoman are classic scripts (Geoman
// extends the global `L`), loaded by index.html before any module; this hands that global on.
export const L = window.L;
