// Sketching on a photo: corners clicked on the shot (pointer events: mouse, touch, pen), Enter or a
// double-click ends the sketch; the server snaps its edges to the photo's line segments and ranks
// the planes it could lie on (with the guidance colour); "create" applies `sketch_on_shot` on the
// chosen plane and the new polygon appears in the model.
import type { GuidanceColour, PlaneCandidate, Vec2 } from "./api";
import type { PointerHandler } from "./input";
import type { ShotView } from "./shotview";
import type { Store } from "./store";

const SVG = "http://www.w3.org/2000/svg";
const SAME_CORNER = 2; // px of the photo: the second click of a double-click repeats the last corner

/** What the panel shows of the sketch; `snapped` once the server has snapped it. */
export interface PhotoSketchState {
  active: boolean;
  corners: Vec2[];
  snapped: { corners: Vec2[]; edges: boolean[] } | null;
  guidance: { colour: GuidanceColour; reason: string } | null;
  candidates: PlaneCandidate[];
  /** Index into `candidates` of the plane "create" uses. */
  chosen: number;
}

export class PhotoSketch implements PointerHandler {
  state: PhotoSketchState = PhotoSketch.empty(false);
  private listeners: (() => void)[] = [];

  constructor(private readonly view: ShotView, private readonly store: Store) {
    view.onChange(() => this.cancel());
    window.addEventListener("keydown", (event) => {
      if (!this.state.active || event.target instanceof HTMLInputElement) return;
      if (event.key === "Enter") void this.finish();
      else if (event.key === "Escape") this.cancel();
      else return;
      event.preventDefault(); // the shot view's own Escape (leave the photo) waits for the next one
    });
  }

  private static empty(active: boolean): PhotoSketchState {
    return { active, corners: [], snapped: null, guidance: null, candidates: [], chosen: 0 };
  }

  onChange(listener: () => void): void { this.listeners.push(listener); }

  /** Start a new sketch on the shot shown. */
  start(): void {
    if (!this.view.shot) return;
    this.state = PhotoSketch.empty(true);
    this.store.status("click the corners on the photo; Enter or double-click ends the sketch");
    this.changed();
  }

  cancel(): void {
    this.state = PhotoSketch.empty(false);
    this.changed();
  }

  choose(index: number): void {
    this.state.chosen = index;
    this.changed();
  }

  click(event: PointerEvent, double: boolean): boolean {
    if (!this.state.active || !this.view.shot || this.state.snapped) return false;
    const pixel = this.view.pixelAt(event.clientX, event.clientY);
    const last = this.state.corners.at(-1);
    if (!(double && last && Math.hypot(pixel[0] - last[0], pixel[1] - last[1]) < SAME_CORNER)) this.state.corners.push(pixel);
    if (double && this.state.corners.length >= 3) void this.finish();
    else this.changed();
    return true;
  }

  /** Snap the sketch on the server, then rank the planes for the snapped polygon. */
  async finish(): Promise<void> {
    const shot = this.view.shot;
    if (!shot || !this.state.active || this.state.snapped) return;
    if (this.state.corners.length < 3) {
      this.store.status("a polygon needs at least three corners", "error");
      return;
    }
    try {
      const snapped = await this.store.api.snapOnShot(shot.id, this.state.corners);
      this.state.snapped = { corners: snapped.corners, edges: snapped.snapped };
      const planes = await this.store.api.planesOnShot(shot.id, snapped.corners);
      this.state.guidance = planes.guidance;
      this.state.candidates = planes.candidates;
      this.state.chosen = 0;
      const count = snapped.snapped.filter(Boolean).length;
      this.store.status(`${count} of ${snapped.snapped.length} edges snapped; ${planes.guidance.reason}`);
    } catch (error) {
      this.store.status(`refused: ${(error as Error).message}`, "error");
    }
    this.changed();
  }

  /** Apply `sketch_on_shot` with the chosen candidate's plane (the best one: "best"). */
  async create(): Promise<boolean> {
    const shot = this.view.shot;
    const { snapped, candidates, chosen } = this.state;
    if (!shot || !snapped || !candidates.length) return false;
    const plane = chosen === 0 ? "best" : candidates[chosen].plane;
    if (plane === null) {
      this.store.status("that segment has no plane in the model; choose the best one", "error");
      return false;
    }
    const ok = await this.store.apply({ op: "sketch_on_shot", shot: shot.id, points: snapped.corners, plane });
    if (ok) this.cancel();
    return ok;
  }

  private changed(): void {
    this.draw();
    this.listeners.forEach((listener) => listener());
  }

  /** The sketch (dashed) and the snapped polygon (snapped edges solid) on the photo. */
  private draw(): void {
    const svg = this.view.drawing;
    svg.replaceChildren();
    const { corners, snapped, guidance } = this.state;
    if (corners.length) svg.append(path(corners, snapped !== null, "shot-sketch"));
    if (snapped) {
      snapped.corners.forEach((a, i) => {
        const b = snapped.corners[(i + 1) % snapped.corners.length];
        svg.append(path([a, b], false, `shot-snapped ${snapped.edges[i] ? "snapped" : "loose"} ${guidance?.colour ?? ""}`));
      });
    }
  }
}

function path(points: Vec2[], closed: boolean, className: string): SVGPathElement {
  const element = document.createElementNS(SVG, "path");
  element.setAttribute("d", points.map(([x, y], i) => `${i ? "L" : "M"}${x} ${y}`).join(" ") + (closed ? " Z" : ""));
  element.setAttribute("class", className);
  element.setAttribute("vector-effect", "non-scaling-stroke");
  return element;
}
