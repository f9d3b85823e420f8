// The texture brush (issue 11, thesis 6.6.2 and Figure 6.6 right): drag over the selected textured
// polygon to repaint the texels under the stroke from one shot, e.g. to remove an occluder. In the 3D
// view that shot is the one picked from the polygon's sources; in the shot view it is the shot being
// looked at, and the pointer's ray goes through that shot's camera. The stroke (the ray's hits on the
// polygon's plane, one every half radius) is drawn as a trail of circles and sent on release as one
// undoable `brush_texture` edit. Pointer events throughout, so a finger paints as a mouse does.
import * as THREE from "three";
import type { Plane, ShotCamera, TextureSource, Vec3 } from "./api";
import type { PointerHandler } from "./input";
import { insideRing, planeCoordinates } from "./planemath";
import { textureRecord } from "./texturelayer";
import type { Editor } from "./ui";

export const MIN_RADIUS = 0.02;   // m
export const MAX_RADIUS = 2;      // m
const RADIUS_STEP = 1.25;         // [ and ] scale the radius by this
const CIRCLE_SEGMENTS = 32;
const SVG = "http://www.w3.org/2000/svg";

type BrushParts = Pick<Editor, "viewport" | "store" | "shotView" | "tools" | "photoSketch">;

interface Stroke {
  polygon: number;
  shot: number;
  plane: Plane;
  radius: number;
  pointer: number;           // the pointer that paints it: a second finger's moves are not the stroke's
  points: THREE.Vector3[];   // world coordinates, on the plane
}

interface WorldRay {
  origin: THREE.Vector3;
  direction: THREE.Vector3;
}

export class TextureBrush implements PointerHandler {
  active = false;
  radius = 0.25;   // m
  /** The shot 3D-view strokes paint with, one of the target polygon's sources. */
  chosenShot: number | null = null;
  /** The target polygon's sources (best first, with their mask colours), once fetched: while brushing,
   * or whenever `legend` asks for them (the mask view's key). */
  sources: { polygon: number; version: number; shots: TextureSource[] } | null = null;
  legend: () => boolean = () => false;
  /** Strokes sent and not yet answered (their trails stay until the texture changes). */
  private sent: Stroke[] = [];
  /** What made the latest stroke: "mouse", "touch" or "pen". */
  lastPointerType = "";
  private stroke: Stroke | null = null;
  private cursor: { plane: Plane; point: THREE.Vector3 } | null = null;
  private asked = "";   // the polygon:version whose sources are being fetched
  private readonly trail: THREE.LineSegments;
  private readonly marks: SVGGElement;
  private listeners: (() => void)[] = [];

  constructor(private readonly parts: BrushParts) {
    const { viewport, store, shotView, tools, photoSketch } = parts;
    this.trail = new THREE.LineSegments(new THREE.BufferGeometry(),
      new THREE.LineBasicMaterial({ color: 0xff9d2e, depthTest: false, transparent: true, opacity: 0.9 }));
    this.trail.renderOrder = 12;
    this.trail.frustumCulled = false;
    viewport.overlay.add(this.trail);
    this.marks = shotView.layer("brush", 30);
    // another tool or a sketch on the photo ends brushing
    tools.onChange(() => { if (tools.tool !== "select") this.stop(); });
    photoSketch.onChange(() => { if (photoSketch.state.active) this.stop(); });
    store.onModel(() => void this.refreshSources());
    shotView.onChange(() => { this.cursor = null; this.changed(); });
    window.addEventListener("keydown", (event) => this.key(event));
  }

  onChange(listener: () => void): void { this.listeners.push(listener); }

  toggle(): void {
    if (this.active) this.stop();
    else this.start();
  }

  start(): void {
    if (this.active) return;
    this.parts.tools.use("select");
    this.parts.photoSketch.cancel();
    this.active = true;
    this.parts.store.status(this.target() !== null
      ? "brush: drag over the selected polygon to repaint it; [ and ] change the radius, Escape ends"
      : "brush: select a textured polygon, then drag over it");
    void this.refreshSources();
    this.changed();
  }

  stop(): void {
    if (!this.active) return;
    this.active = false;
    this.stroke = null;
    this.cursor = null;
    this.changed();
    void this.refreshSources(); // dropped unless the mask view keeps them as its key
  }

  setRadius(radius: number): void {
    this.radius = Math.min(MAX_RADIUS, Math.max(MIN_RADIUS, radius));
    this.changed();
  }

  choose(shot: number): void {
    this.chosenShot = shot;
    this.changed();
  }

  /** The shot a stroke paints with now: the one looked at in the shot view, else the chosen one. */
  paintShot(): number | null {
    return this.viewedShot() ?? this.chosenShot;
  }

  /** The shot the shot view shows (null: the 3D view). */
  viewedShot(): number | null {
    return this.parts.shotView.shot?.id ?? null;
  }

  /** The polygon strokes repaint: the selected polygon, if it has a texture. */
  target(): number | null {
    const polygon = this.parts.store.selectedPolygon();
    return polygon && textureRecord(this.parts.store.model, polygon.id) ? polygon.id : null;
  }

  /** The points of the stroke under way (world coordinates), for the test hook. */
  strokePoints(): Vec3[] {
    return (this.stroke?.points ?? []).map((p) => p.toArray() as Vec3);
  }

  down(event: PointerEvent): boolean {
    if (!this.active) return false;
    const { store } = this.parts;
    const id = this.target();
    const polygon = store.polygon(id);
    const plane = polygon && store.plane(polygon.plane);
    if (!polygon || !plane) return false; // a click selects, a drag orbits
    const hit = this.hitOn(plane, event);
    const uv = hit && planeCoordinates(plane, hit.toArray() as Vec3);
    if (!uv || !insideRing(uv, polygon.outer) || polygon.holes.some((hole) => insideRing(uv, hole))) return false;
    const shot = this.paintShot();
    if (shot === null) {
      store.status("choose the shot to paint with in the Brush panel", "error");
      return true;
    }
    this.stroke = { polygon: polygon.id, shot, plane, radius: this.radius, pointer: event.pointerId, points: [hit!] };
    this.lastPointerType = event.pointerType;
    this.draw();
    return true;
  }

  move(event: PointerEvent): void {
    const stroke = this.stroke;
    const hit = stroke?.pointer === event.pointerId && this.hitOn(stroke.plane, event);
    if (!stroke || !hit) return;
    // one point every half radius along the drag, so the circles overlap into a band
    const spacing = stroke.radius / 2;
    let last = stroke.points[stroke.points.length - 1];
    const step = hit.clone().sub(last);
    const length = step.length();
    step.normalize();
    for (let travelled = spacing; travelled <= length; travelled += spacing) {
      last = last.clone().addScaledVector(step, spacing);
      stroke.points.push(last);
    }
    this.draw();
  }

  /** The stroke ends when any of its pointers lifts (the router ends the drag then). */
  up(event: PointerEvent): void {
    this.move(event);
    const stroke = this.stroke;
    this.stroke = null;
    if (!stroke) return;
    // the stroke ends where the pointer lifted, not at the last half-radius step before it
    const end = stroke.pointer === event.pointerId ? this.hitOn(stroke.plane, event) : null;
    if (end && end.distanceTo(stroke.points[stroke.points.length - 1]) > stroke.radius / 8) stroke.points.push(end);
    void this.send(stroke);
  }

  hover(event: PointerEvent): void {
    if (!this.active) return;
    const polygon = this.parts.store.polygon(this.target());
    const plane = polygon && this.parts.store.plane(polygon.plane);
    const point = plane ? this.hitOn(plane, event) : null;
    this.cursor = plane && point ? { plane, point } : null;
    this.draw();
  }

  get sending(): number { return this.sent.length; }

  private async send(stroke: Stroke): Promise<void> {
    this.sent.push(stroke);
    this.changed();
    const { store } = this.parts;
    const ok = await store.apply({ op: "brush_texture", polygon: stroke.polygon, shot: stroke.shot,
      points: stroke.points.map((p) => p.toArray()), radius: stroke.radius });
    this.sent.splice(this.sent.indexOf(stroke), 1);
    this.changed();
    const hidden = ok ? textureRecord(store.model, stroke.polygon)?.unreached ?? 0 : 0;
    if (hidden) {
      store.status(`brushed from shot ${stroke.shot}; ${hidden} texels under the stroke are hidden from it and keep their shot`);
    }
  }

  /** Fetch the target polygon's sources when the target or its texture changed (texel counts move). */
  async refreshSources(): Promise<void> {
    const id = this.active || this.legend() ? this.target() : null;
    const record = id === null ? undefined : textureRecord(this.parts.store.model, id);
    if (id === null || !record) {
      if (this.sources) {
        this.sources = null;
        this.changed();
      }
      return;
    }
    const key = `${id}:${record.version}`;
    if ((this.sources?.polygon === id && this.sources.version === record.version) || this.asked === key) return;
    this.asked = key;
    try {
      const { sources } = await this.parts.store.api.textureSources(id);
      if (this.target() !== id) return;
      this.sources = { polygon: id, version: record.version, shots: sources };
      if (!sources.some((source) => source.shot === this.chosenShot)) this.chosenShot = sources[0]?.shot ?? null;
    } catch (error) {
      this.parts.store.status(`the sources of polygon ${id} did not load: ${(error as Error).message}`, "error");
    } finally {
      if (this.asked === key) this.asked = "";
    }
    this.changed();
  }

  /** Where the pointer's ray meets `plane` (world coordinates), or null: parallel, or behind. */
  private hitOn(plane: Plane, event: PointerEvent): THREE.Vector3 | null {
    const ray = this.pointerRay(event);
    if (!ray) return null;
    const normal = new THREE.Vector3(...plane.normal);
    const facing = normal.dot(ray.direction);
    if (Math.abs(facing) < 1e-9) return null;
    const along = new THREE.Vector3(...plane.origin).sub(ray.origin).dot(normal) / facing;
    return along > 0 ? ray.origin.clone().addScaledVector(ray.direction, along) : null;
  }

  /** The pointer's ray in world coordinates: through the shown shot's camera in the shot view. */
  private pointerRay(event: PointerEvent): WorldRay | null {
    const { shotView, viewport } = this.parts;
    if (shotView.shot) {
      return shotView.placed ? rayThroughPixel(shotView.placed, shotView.pixelAt(event.clientX, event.clientY)) : null;
    }
    const { ray } = viewport.rayAt(event.clientX, event.clientY);
    return { origin: ray.origin.clone().add(viewport.origin), direction: ray.direction.clone() };
  }

  private key(event: KeyboardEvent): void {
    const target = event.target;
    const typing = (target instanceof HTMLInputElement && !["checkbox", "radio", "range"].includes(target.type)) ||
      target instanceof HTMLSelectElement || target instanceof HTMLTextAreaElement;
    if (typing || event.ctrlKey || event.metaKey || event.altKey || document.querySelector("dialog[open]")) return;
    if (event.key === "b" || event.key === "B") this.toggle();
    else if (!this.active) return;
    else if (event.key === "[") this.setRadius(this.radius / RADIUS_STEP);
    else if (event.key === "]") this.setRadius(this.radius * RADIUS_STEP);
    else if (event.key === "Escape") this.stop();
    else return;
    event.preventDefault(); // Escape ends brushing only, not the shot view too
  }

  private changed(): void {
    this.draw();
    this.listeners.forEach((listener) => listener());
  }

  /** The strokes' circles (under way and sent) or the cursor's one, in 3D and over the photo in the shot view. */
  private draw(): void {
    const { viewport, shotView } = this.parts;
    const strokes = [...this.sent, ...(this.stroke ? [this.stroke] : [])];
    const cursor = this.active && !this.stroke && this.cursor;
    const rings = [
      ...strokes.flatMap((stroke) => stroke.points.map((centre) => circle(stroke.plane, centre, stroke.radius))),
      ...(cursor ? [circle(cursor.plane, cursor.point, this.radius)] : []),
    ];
    const positions = rings.flatMap((ring) => ring.flatMap((p, i) => {
      const q = ring[(i + 1) % ring.length];
      return [p.x - viewport.origin.x, p.y - viewport.origin.y, p.z - viewport.origin.z,
        q.x - viewport.origin.x, q.y - viewport.origin.y, q.z - viewport.origin.z];
    }));
    this.trail.geometry.setAttribute("position", new THREE.Float32BufferAttribute(positions, 3));
    const placed = shotView.shot ? shotView.placed : null;
    if (placed) {
      this.marks.replaceChildren(...rings.map((ring) => {
        const path = document.createElementNS(SVG, "path");
        path.setAttribute("d", ring.map((p, i) => {
          const [x, y] = pixelOf(placed, p);
          return `${i ? "L" : "M"}${x} ${y}`;
        }).join(" ") + " Z");
        path.setAttribute("vector-effect", "non-scaling-stroke");
        return path;
      }));
    } else {
      this.marks.replaceChildren();
    }
    viewport.requestRender();
  }
}

/** A circle of `radius` about `centre` in the plane (world coordinates). */
function circle(plane: Plane, centre: THREE.Vector3, radius: number): THREE.Vector3[] {
  const u = new THREE.Vector3(...plane.u), v = new THREE.Vector3(...plane.v);
  return Array.from({ length: CIRCLE_SEGMENTS }, (_, i) => {
    const angle = (2 * Math.PI * i) / CIRCLE_SEGMENTS;
    return centre.clone().addScaledVector(u, radius * Math.cos(angle)).addScaledVector(v, radius * Math.sin(angle));
  });
}

function cameraMatrices(placed: ShotCamera): { projection: THREE.Matrix4; world: THREE.Matrix4 } {
  // the server's matrices are row-major; three's are column-major
  return {
    projection: new THREE.Matrix4().fromArray(placed.projection.flat()).transpose(),
    world: new THREE.Matrix4().fromArray(placed.matrix_world.flat()).transpose(),
  };
}

/** The ray from the shot's centre through photo pixel (x, y) (the top-left pixel's centre at 0.5). */
export function rayThroughPixel(placed: ShotCamera, [x, y]: [number, number]): WorldRay {
  const { projection, world } = cameraMatrices(placed);
  const ndc = new THREE.Vector3((2 * x) / placed.width - 1, 1 - (2 * y) / placed.height, 0.5);
  const point = ndc.applyMatrix4(projection.invert()).applyMatrix4(world);
  const origin = new THREE.Vector3(...placed.position);
  return { origin, direction: point.sub(origin).normalize() };
}

/** The photo pixel a world point projects to in the shot. */
export function pixelOf(placed: ShotCamera, point: THREE.Vector3): [number, number] {
  const { projection, world } = cameraMatrices(placed);
  const ndc = point.clone().applyMatrix4(world.invert()).applyMatrix4(projection);
  return [((ndc.x + 1) / 2) * placed.width, ((1 - ndc.y) / 2) * placed.height];
}
