// The /api/live WebSocket, off the main thread. Chromium hands a large answer (e.g. eight controllers, ~0.5 MB)
// to the socket's thread in many chunks; on the main thread each chunk is a task that waits behind a frame while
// the user drags. Here they are joined, and the page gets each answer as one message.
//
// Page → worker: {open: url} | {send: text} | {close: true}. Worker → page: {open: true} | {data: text} | {closed: true}.

const scope = self as unknown as { onmessage: ((event: MessageEvent) => void) | null; postMessage(message: unknown): void };
let socket: WebSocket | null = null;

scope.onmessage = (event: MessageEvent) => {
  const message = event.data as { open?: string; send?: string; close?: boolean };
  if (message.open !== undefined) {
    socket = new WebSocket(message.open);
    socket.onopen = () => scope.postMessage({ open: true });
    socket.onmessage = (answer) => scope.postMessage({ data: String(answer.data) });
    socket.onclose = () => scope.postMessage({ closed: true });
  } else if (message.send !== undefined) {
    socket?.send(message.send);
  } else if (message.close) {
    socket?.close();
  }
};
