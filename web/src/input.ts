// Pointer routing for the viewport. Pointer events cover mouse, touch and pen alike. Handlers see
// events before the orbit controls (capture phase): one that claims a press owns the drag, and a
// press that barely moves becomes a click; everything else falls through to orbit/pan/zoom.

export interface PointerHandler {
  /** Return true to own this press (its moves and release); the camera then stays put. */
  down?(event: PointerEvent): boolean;
  move?(event: PointerEvent): void;
  up?(event: PointerEvent): void;
  /** Return true when the click was used; `double` for the second of two quick clicks. */
  click?(event: PointerEvent, double: boolean): boolean;
  hover?(event: PointerEvent): void;
}

const CLICK_SLOP = 5;          // px a press may move and still be a click
const DOUBLE_CLICK_MS = 400;

export class PointerRouter {
  private handlers: PointerHandler[] = [];
  private owner: PointerHandler | null = null;
  private press: { x: number; y: number; id: number } | null = null;
  private pointers = new Set<number>();
  private lastClick = { x: NaN, y: NaN, time: -Infinity };

  constructor(private readonly element: HTMLElement) {
    element.addEventListener("pointerdown", (e) => this.down(e), { capture: true });
    element.addEventListener("pointermove", (e) => this.move(e), { capture: true });
    element.addEventListener("pointerup", (e) => this.up(e), { capture: true });
    element.addEventListener("pointercancel", (e) => this.cancel(e), { capture: true });
  }

  /** Handlers are asked in the order they were added. */
  add(handler: PointerHandler): void {
    this.handlers.push(handler);
  }

  private down(event: PointerEvent): void {
    // presses on overlays (help, badges) are theirs, not the scene's
    if (!(event.target instanceof HTMLCanvasElement)) return;
    this.pointers.add(event.pointerId);
    if (this.pointers.size > 1) {
      this.press = null; // a second finger: a pinch or two-finger pan, never a click
      return;
    }
    this.press = { x: event.clientX, y: event.clientY, id: event.pointerId };
    if (event.button !== 0) return;
    this.owner = this.handlers.find((handler) => handler.down?.(event)) ?? null;
    if (this.owner) {
      event.stopPropagation();
      this.element.setPointerCapture(event.pointerId);
    }
  }

  private move(event: PointerEvent): void {
    if (this.owner) {
      event.stopPropagation();
      this.owner.move?.(event);
    } else if (this.pointers.size === 0) {
      this.handlers.forEach((handler) => handler.hover?.(event));
    }
  }

  private up(event: PointerEvent): void {
    this.pointers.delete(event.pointerId);
    const press = this.press;
    if (this.owner) {
      event.stopPropagation();
      this.owner.up?.(event);
      this.owner = null;
      this.press = null;
      return;
    }
    if (!press || press.id !== event.pointerId || event.button !== 0) return;
    this.press = null;
    if (Math.hypot(event.clientX - press.x, event.clientY - press.y) > CLICK_SLOP) return;
    const double =
      event.timeStamp - this.lastClick.time < DOUBLE_CLICK_MS &&
      Math.hypot(event.clientX - this.lastClick.x, event.clientY - this.lastClick.y) < 2 * CLICK_SLOP;
    this.lastClick = { x: event.clientX, y: event.clientY, time: double ? -Infinity : event.timeStamp };
    this.handlers.some((handler) => handler.click?.(event, double));
  }

  private cancel(event: PointerEvent): void {
    this.pointers.delete(event.pointerId);
    this.owner = null;
    this.press = null;
  }
}
