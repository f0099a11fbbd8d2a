/**
 * The `/twin` WebSocket, reconnected automatically with a capped back-off.
 *
 * No DOM: it takes a WebSocket constructor (the browser's by default) and reports
 * validated messages through callbacks.
 */

import { encodeClientMessage, parseServerMessage, type ClientMessage, type ServerMessage } from './protocol';

/** Delay before reconnection attempt `attempt` (0-based), ms: 0.5, 1, 2, 4, then 5 s. */
export function reconnectDelayMs(attempt: number): number {
  return Math.min(5000, 500 * 2 ** Math.max(0, attempt));
}

/** `ws(s)://host/twin` for a page served at `protocol//host`. */
export function twinUrl(location: { protocol: string; host: string }): string {
  return `${location.protocol === 'https:' ? 'wss:' : 'ws:'}//${location.host}/twin`;
}

export interface ConnectionHandlers {
  onOpen(): void;
  onClose(retryInMs: number): void;
  onMessage(message: ServerMessage): void;
  onInvalid(error: string): void;
}

type SocketLike = Pick<WebSocket, 'send' | 'close' | 'readyState'> & {
  onopen: ((ev: Event) => unknown) | null;
  onclose: ((ev: CloseEvent) => unknown) | null;
  onerror: ((ev: Event) => unknown) | null;
  onmessage: ((ev: MessageEvent) => unknown) | null;
};

export class TwinConnection {
  private socket: SocketLike | null = null;
  private attempt = 0;
  private timer: ReturnType<typeof setTimeout> | null = null;
  private stopped = false;

  constructor(
    readonly url: string,
    private readonly handlers: ConnectionHandlers,
    private readonly makeSocket: (url: string) => SocketLike = (u) => new WebSocket(u),
  ) {}

  get open(): boolean {
    return this.socket !== null && this.socket.readyState === 1;
  }

  connect(): void {
    this.stopped = false;
    let socket: SocketLike;
    try {
      socket = this.makeSocket(this.url);
    } catch {
      this.scheduleReconnect();
      return;
    }
    this.socket = socket;
    socket.onopen = () => {
      this.attempt = 0;
      this.handlers.onOpen();
    };
    socket.onmessage = (ev: MessageEvent) => {
      if (typeof ev.data !== 'string') {
        this.handlers.onInvalid('binary frame');
        return;
      }
      const result = parseServerMessage(ev.data);
      if (result.ok) this.handlers.onMessage(result.message);
      else this.handlers.onInvalid(result.error);
    };
    socket.onerror = () => {
      // A close event always follows; reconnection is handled there.
    };
    socket.onclose = () => {
      if (this.socket === socket) this.socket = null;
      this.scheduleReconnect();
    };
  }

  /** @returns false when the socket is not open (the message is dropped). */
  send(message: ClientMessage): boolean {
    if (!this.open || this.socket === null) return false;
    this.socket.send(encodeClientMessage(message));
    return true;
  }

  close(): void {
    this.stopped = true;
    if (this.timer !== null) clearTimeout(this.timer);
    this.timer = null;
    this.socket?.close();
    this.socket = null;
  }

  private scheduleReconnect(): void {
    if (this.stopped || this.timer !== null) return;
    const delay = reconnectDelayMs(this.attempt);
    this.attempt += 1;
    this.handlers.onClose(delay);
    this.timer = setTimeout(() => {
      this.timer = null;
      this.connect();
    }, delay);
  }
}
