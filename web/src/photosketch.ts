// Sketching on photos (thesis 6.4, 6.5): corners clicked on the shot (pointer events: mouse, touch,
// pen), Enter or a double-click ends the sketch; the server snaps its edges to the photo's line
// segments and ranks the planes it could lie on (with the guidance colour). The polygon can then be
// placed in further shots (multi-shot, 6.4.1): moving to another shot asks the server for
// suggestions (6.5.2), drawn on the photo; a click inside one picks it, "skip" drops them and the
// polygon can be sketched there by hand instead. Each placement updates the guidance (yellow in two
// shots, green in three). "Create" applies `sketch_on_shot`: on the chosen plane for a polygon in
// one shot, by DLT over every placement otherwise.
import type { GuidanceColour, PlaneCandidate, ShotPlacement, Suggestion, Vec2, Vec3 } from "./api";
import type { PointerHandler } from "./input";
import { insideRing } from "./planemath";
import type { ShotView } from "./shotview";
import type { Store } from "./store";

const SVG = "http://www.w3.org/2000/svg";
const SAME_CORNER = 2; // px of the photo: the second click of a double-click repeats the last corner

/** The polygon in one shot: its corners (in the first shot's order) and which edges snapped. */
export interface PhotoView {
  shot: number;
  corners: Vec2[];
  edges: boolean[];
}

/** What the panel shows of the sketch. */
export interface PhotoSketchState {
  active: boolean;
  /** Corners clicked in the shot shown, not yet snapped. */
  corners: Vec2[];
  /** The first placement's snap (the sketch in the shot it was started in), once snapped. */
  snapped: { corners: Vec2[]; edges: boolean[] } | null;
  /** Where the polygon is placed so far; the first is where it was sketched. */
  views: PhotoView[];
  /** Suggestions for the shot shown (one without a placement yet), best first. */
  suggestions: Suggestion[];
  /** The polygon's projection into the shot shown through its provisional 3D corners (drawn faintly). */
  projection: Vec2[] | null;
  /** Suggestions are being asked for. */
  suggesting: boolean;
  /** In the shot shown the suggestions were skipped (or none came): clicks sketch by hand. */
  skipped: boolean;
  guidance: { colour: GuidanceColour; reason: string } | null;
  candidates: PlaneCandidate[];
  /** Index into `candidates` of the plane "create" uses (a polygon in one shot). */
  chosen: number;
  /** With two or more placements: the DLT corners and the largest reprojection residual. */
  triangulated: { corners: Vec3[]; residual_px: number } | null;
  /** The plane of an existing polygon the sketch is drawn on (6.4.3), or null. */
  plane: number | null;
}

export class PhotoSketch implements PointerHandler {
  state: PhotoSketchState = PhotoSketch.empty(false);
  private listeners: (() => void)[] = [];
  private readonly layer: SVGGElement;

  constructor(private readonly view: ShotView, private readonly store: Store) {
    this.layer = view.layer("sketch", 20);
    view.onChange(() => this.shotChanged());
    window.addEventListener("keydown", (event) => {
      if (!this.state.active || event.target instanceof HTMLInputElement) return;
      if (event.key === "Enter") void this.finish();
      else if (event.key === "Escape") this.cancel();
      else if (event.key.toLowerCase() === "x" && this.state.suggestions.length) this.skip();
      else return;
      event.preventDefault(); // the shot view's own Escape (leave the photo) waits for the next one
    });
  }

  private static empty(active: boolean): PhotoSketchState {
    return { active, corners: [], snapped: null, views: [], suggestions: [], projection: null, suggesting: false,
      skipped: false, guidance: null, candidates: [], chosen: 0, triangulated: null, plane: null };
  }

  onChange(listener: () => void): void { this.listeners.push(listener); }

  /** The placement in the shot shown, if the polygon has one there. */
  get here(): PhotoView | undefined {
    return this.state.views.find((view) => view.shot === this.view.shot?.id);
  }

  /** Start a new sketch on the shot shown; on `plane` (an existing polygon's, 6.4.3) if given. */
  start(plane: number | null = null): void {
    if (!this.view.shot) return;
    this.state = { ...PhotoSketch.empty(true), plane };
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

  /** Drop the suggestions of the shot shown: the polygon can be sketched here by hand, or not at all. */
  skip(): void {
    this.state.suggestions = [];
    this.state.skipped = true;
    this.store.status("suggestions skipped: click the corners here by hand, or move on to another shot");
    this.changed();
  }

  click(event: PointerEvent, double: boolean): boolean {
    const state = this.state;
    if (!state.active || !this.view.shot || this.here || state.suggesting) return false;
    const pixel = this.view.pixelAt(event.clientX, event.clientY);
    if (state.suggestions.length) {
      this.pick(pixel);
      return true;
    }
    const last = state.corners.at(-1);
    if (!(double && last && Math.hypot(pixel[0] - last[0], pixel[1] - last[1]) < SAME_CORNER)) state.corners.push(pixel);
    if (double && state.corners.length >= 3) void this.finish();
    else this.changed();
    return true;
  }

  /** Snap the corners clicked in the shot shown: the first placement, or a further one. */
  async finish(): Promise<void> {
    const shot = this.view.shot;
    if (!shot || !this.state.active || this.here || this.state.suggestions.length) return;
    if (this.state.corners.length < 3) {
      this.store.status("a polygon needs at least three corners", "error");
      return;
    }
    const first = this.state.views[0];
    if (first && this.state.corners.length !== first.corners.length) {
      this.store.status(`the polygon has ${first.corners.length} corners in shot ${first.shot}: click as many here`, "error");
      return;
    }
    try {
      const snapped = await this.store.api.snapOnShot(shot.id, this.state.corners);
      if (this.view.shot !== shot) return;
      // a sketch by hand in a further shot may start at another corner or run the other way round
      const order = first ? orderLike(snapped.corners, first.corners) : snapped.corners.map((_, i) => i);
      await this.place({ shot: shot.id, ...reordered(snapped.corners, snapped.snapped, order) });
      const count = snapped.snapped.filter(Boolean).length;
      this.store.status(`${count} of ${snapped.snapped.length} edges snapped; ${this.state.guidance?.reason ?? ""}`);
    } catch (error) {
      this.store.status(`refused: ${(error as Error).message}`, "error");
      this.changed();
    }
  }

  /** Apply `sketch_on_shot`: by DLT over the placements when there are two or more, else on the
   * existing polygon's plane it was started on, else on the chosen candidate's plane (the best
   * one: "best"). */
  async create(): Promise<boolean> {
    const { views, candidates, chosen, plane: onPlane } = this.state;
    const [first, ...further] = views;
    if (!first) return false;
    let operation: Record<string, unknown>;
    if (further.length) {
      operation = { shot: first.shot, points: first.corners, views: further.map(placement) };
    } else if (onPlane !== null) {
      operation = { shot: first.shot, points: first.corners, plane: onPlane };
    } else {
      if (!candidates.length) return false;
      const plane = chosen === 0 ? "best" : candidates[chosen].plane;
      if (plane === null) {
        this.store.status("that segment has no plane in the model; choose the best one", "error");
        return false;
      }
      operation = { shot: first.shot, points: first.corners, plane };
    }
    const ok = await this.store.apply({ op: "sketch_on_shot", ...operation });
    if (ok) this.cancel();
    return ok;
  }

  /** The suggestion containing `pixel` (the smallest, for nested ones) becomes this shot's placement. */
  private pick(pixel: Vec2): void {
    const shot = this.view.shot!;
    const containing = this.state.suggestions.filter((s) => insideRing(pixel, s.corners));
    if (!containing.length) {
      this.store.status("click inside a suggestion to pick it, or skip them (X) to sketch by hand");
      return;
    }
    const chosen = containing.reduce((best, s) => (area(s.corners) < area(best.corners) ? s : best));
    void this.place({ shot: shot.id, corners: chosen.corners, edges: chosen.snapped })
      .then(() => this.store.status(`suggestion picked in shot ${shot.id}; ${this.state.guidance?.reason ?? ""}`))
      .catch((error) => this.store.status(`refused: ${(error as Error).message}`, "error"));
  }

  /** Add a placement once the server has given the guidance for it (and the DLT with two or more
   * placements); a refusal (e.g. views too alike to triangulate) leaves the sketch as it was. */
  private async place(view: PhotoView): Promise<void> {
    const state = this.state;
    const views = [...state.views, view];
    const [first, ...further] = views;
    const planes = await this.store.api.planesOnShot(first.shot, first.corners, further.map(placement), state.plane);
    if (this.state !== state) return; // cancelled meanwhile
    state.views = views;
    state.suggestions = [];
    state.projection = null;
    state.corners = [];
    state.guidance = planes.guidance;
    state.triangulated = planes.triangulated ?? null;
    if (!further.length) {
      state.snapped = { corners: view.corners, edges: view.edges };
      state.candidates = planes.candidates;
      state.chosen = 0;
    }
    this.changed();
  }

  /** Another shot: a sketch with placements carries on there (suggestions asked for); an unfinished
   * one, or leaving for the 3D view, ends it. */
  private shotChanged(): void {
    const state = this.state;
    if (!state.active) return;
    if (!this.view.shot || !state.views.length) {
      this.cancel();
      return;
    }
    state.corners = [];
    state.suggestions = [];
    state.projection = null;
    state.skipped = false;
    if (!this.here) void this.suggest(this.view.shot.id);
    this.changed();
  }

  private async suggest(shot: number): Promise<void> {
    const state = this.state;
    state.suggesting = true;
    this.changed();
    // a polygon in one shot is projected on its existing polygon's plane or its plane candidate's;
    // else the server triangulates the placements, or finds a stand-in plane around it
    const single = state.views.length === 1;
    const candidate = single ? state.candidates[state.chosen] : undefined;
    const on = single && state.plane !== null ? { plane: state.plane } : candidate ? { segment: candidate.segment } : {};
    try {
      const found = await this.store.api.suggestOnShot(shot, state.views.map(placement), on);
      if (this.state !== state || this.view.shot?.id !== shot) return;
      state.suggestions = found.suggestions;
      state.projection = found.projection;
      state.skipped = !found.suggestions.length;
      this.store.status(found.suggestions.length
        ? `${found.suggestions.length} suggestion(s): click one to pick it, X skips them`
        : `no suggestion here: click the ${state.views[0].corners.length} corners by hand, or move on`);
    } catch (error) {
      state.skipped = true;
      this.store.status(`no suggestions: ${(error as Error).message}`, "error");
    } finally {
      state.suggesting = false;
      this.changed();
    }
  }

  private changed(): void {
    this.draw();
    this.listeners.forEach((listener) => listener());
  }

  /** On the photo: this shot's placement (snapped edges solid) or its suggestions (numbered, dashed)
   * or else the polygon's projection (faint), and the corners clicked so far (dashed); the first
   * corner of each polygon is marked, as placements keep the first shot's corner order. */
  private draw(): void {
    this.layer.replaceChildren();
    const { corners, suggestions, guidance, active } = this.state;
    if (!active) return;
    const here = this.here;
    if (here) {
      here.corners.forEach((a, i) => {
        const b = here.corners[(i + 1) % here.corners.length];
        this.layer.append(path([a, b], false, `shot-snapped ${here.edges[i] ? "snapped" : "loose"} ${guidance?.colour ?? ""}`));
      });
      this.layer.append(marker(here.corners[0]));
    }
    suggestions.forEach((suggestion, index) => {
      const outline = path(suggestion.corners, true, `shot-suggestion${index === 0 ? " best" : ""}`);
      outline.dataset.suggestion = String(index);
      this.layer.append(outline, marker(suggestion.corners[0]), label(suggestion.corners, String(index + 1)));
    });
    if (!here && !suggestions.length && this.state.projection) {
      this.layer.append(path(this.state.projection, true, "shot-projection")); // where the polygon projects
    }
    if (corners.length) this.layer.append(path(corners, false, "shot-sketch"), marker(corners[0]));
  }
}

function placement(view: PhotoView): ShotPlacement {
  return { shot: view.shot, points: view.corners };
}

/** Corner indices that put `corners` (the polygon sketched by hand in a further shot) in the order
 * of `reference` (its first placement): the same orientation (a planar polygon seen from its front
 * turns the same way in every shot), then the start whose corners lie where the reference's do in
 * the polygon (both centred and scaled; neighbouring shots show it turned little). */
function orderLike(corners: Vec2[], reference: Vec2[]): number[] {
  const n = corners.length;
  const identity = corners.map((_, i) => i);
  if (n !== reference.length) return identity;
  const normalised = (ring: Vec2[]): Vec2[] => {
    const [cx, cy] = ring.reduce(([x, y], [u, v]) => [x + u / n, y + v / n], [0, 0]);
    const size = Math.sqrt(ring.reduce((sum, [x, y]) => sum + (x - cx) ** 2 + (y - cy) ** 2, 0) / n) || 1;
    return ring.map(([x, y]) => [(x - cx) / size, (y - cy) / size]);
  };
  const [mine, theirs] = [normalised(corners), normalised(reference)];
  const direction = Math.sign(signedArea(corners)) === Math.sign(signedArea(reference)) ? 1 : -1;
  let best = identity, cost = Infinity;
  for (let start = 0; start < n; start++) {
    const order = identity.map((i) => (start + direction * i + 2 * n) % n);
    const total = order.reduce((sum, k, i) => sum + (mine[k][0] - theirs[i][0]) ** 2 + (mine[k][1] - theirs[i][1]) ** 2, 0);
    if (total < cost) [best, cost] = [order, total];
  }
  return best;
}

/** A snapped polygon's corners and edges (edge i from corner i to i + 1) in the corner order `order`. */
function reordered(corners: Vec2[], edges: boolean[], order: number[]): { corners: Vec2[]; edges: boolean[] } {
  const n = order.length;
  const forward = n < 2 || order[1] === (order[0] + 1) % n;
  return { corners: order.map((k) => corners[k]), edges: order.map((k) => edges[forward ? k : (k - 1 + n) % n]) };
}

function signedArea(ring: Vec2[]): number {
  return ring.reduce((sum, [x, y], i) => {
    const [u, v] = ring[(i + 1) % ring.length];
    return sum + x * v - u * y;
  }, 0) / 2;
}

function area(ring: Vec2[]): number {
  return Math.abs(signedArea(ring));
}

function path(points: Vec2[], closed: boolean, className: string): SVGPathElement {
  const element = document.createElementNS(SVG, "path");
  element.setAttribute("d", points.map(([x, y], i) => `${i ? "L" : "M"}${x} ${y}`).join(" ") + (closed ? " Z" : ""));
  element.setAttribute("class", className);
  element.setAttribute("vector-effect", "non-scaling-stroke");
  return element;
}

function marker([x, y]: Vec2): SVGCircleElement {
  const element = document.createElementNS(SVG, "circle");
  element.setAttribute("cx", String(x));
  element.setAttribute("cy", String(y));
  element.setAttribute("r", "3");
  element.setAttribute("class", "shot-first-corner");
  return element;
}

function label(corners: Vec2[], text: string): SVGTextElement {
  const element = document.createElementNS(SVG, "text");
  const [x, y] = corners.reduce(([sx, sy], [u, v]) => [sx + u / corners.length, sy + v / corners.length], [0, 0]);
  element.setAttribute("x", String(x));
  element.setAttribute("y", String(y));
  element.setAttribute("class", "shot-suggestion-label");
  element.textContent = text;
  return element;
}
