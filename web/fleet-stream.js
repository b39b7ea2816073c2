// The live fleet stream from the gateway's /api/ws, reconnecting when the link drops.

export function connectFleet({ onMessage, onStatus }) {
  let delayMs = 500;
  function open() {
    const proto = window.location.protocol === 'https:' ? 'wss' : 'ws';
    const socket = new WebSocket(`${proto}://${window.location.host}/api/ws`);
    onStatus('connecting');
    socket.onopen = () => {
      delayMs = 500;
      onStatus('open');
    };
    socket.onmessage = (event) => {
      try {
        onMessage(JSON.parse(event.data));
      } catch (err) {
        console.warn('bad message from the gateway', err);
      }
    };
    socket.onclose = () => {
      onStatus('closed');
      setTimeout(open, delayMs);
      delayMs = Math.min(delayMs * 2, 5000);
    };
  }
  open();
}
