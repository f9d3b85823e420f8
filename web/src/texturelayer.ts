// Polygon textures in the 3D view (issue 11, thesis 6.6.2): each textured polygon shows its texture,
// or its source mask in false colour (which shot every texel comes from, Figure 6.7), or its label
// colour like the rest. Images are fetched per (polygon, version, kind); a new version (texturing,
// a brush stroke, undo, redo) keeps the old image on show until its replacement has loaded, and an
// image the model no longer names is disposed.
import * as THREE from "three";
import type { Api, Model, TextureRecord, Vec2, Vec3 } from "./api";
import type { FaceTexture } from "./polygons";
import type { Viewport } from "./scene";

export type SurfaceColouring = "texture" | "mask" | "labels";
export const SURFACE_COLOURINGS: SurfaceColouring[] = ["texture", "mask", "labels"];

interface Shown {
  key: string;
  version: number;
  kind: "image" | "mask";
  face: FaceTexture;
}

/** The texture record of polygon `id` in `model`, if it has one. */
export function textureRecord(model: Model | null, id: number): TextureRecord | undefined {
  return model?.textures?.find((record) => record.polygon === id);
}

/** Texture coordinates of a world point by the record's frame: row 0 at V = 0 (no flip). */
export function textureUv(record: TextureRecord, point: Vec3): Vec2 {
  const relative = point.map((x, axis) => x - record.origin[axis]);
  const along = (axis: Vec3) => relative.reduce((sum, x, i) => sum + x * axis[i], 0);
  const t = record.texels_per_metre;
  return [(along(record.u) * t) / record.width, (along(record.v) * t) / record.height];
}

export class TextureLayer {
  colouring: SurfaceColouring = "texture";
  private records = new Map<number, TextureRecord>();
  private textures = new Map<string, THREE.Texture>();
  private loading = new Set<string>();
  private failed = new Set<string>();   // reported once, not fetched again
  private shown = new Map<number, Shown>();
  private listeners: (() => void)[] = [];
  private project = 0;   // counts project switches: an image fetched for the last project is dropped

  /** `report` shows what went wrong (an image that did not load) to the user. */
  constructor(private readonly viewport: Viewport, private readonly api: Api,
    private readonly report: (text: string) => void) {
    viewport.polygons.textureOf = (id) => this.shown.get(id)?.face ?? null;
  }

  onChange(listener: () => void): void { this.listeners.push(listener); }

  setModel(model: Model): void {
    this.records = new Map((model.textures ?? []).map((record) => [record.polygon, record]));
    this.sync();
  }

  /** Forget every image before another project opens (its polygon ids and versions mean other images). */
  reset(): void {
    this.project++;
    this.records.clear();
    this.failed.clear();
    this.sync();
  }

  setColouring(colouring: SurfaceColouring): void {
    this.colouring = colouring;
    this.sync();
  }

  /** What each polygon shows now: its version and kind (the test hook, the panel). */
  state(): Record<number, { version: number; kind: "image" | "mask" }> {
    return Object.fromEntries([...this.shown].map(([id, { version, kind }]) => [id, { version, kind }]));
  }

  /** Whether every textured polygon shows the image of its current version in the current colouring. */
  settled(): boolean {
    if (this.colouring === "labels") return this.shown.size === 0;
    return [...this.records.values()].every((record) => this.shown.get(record.polygon)?.key === this.keyOf(record));
  }

  private kind(): "image" | "mask" {
    return this.colouring === "mask" ? "mask" : "image";
  }

  private keyOf(record: TextureRecord): string {
    return `${record.polygon}:${record.version}:${this.kind()}`;
  }

  /** Show what is loaded, fetch what is missing, drop what nothing names any more. */
  private sync(): void {
    const wanted = this.colouring === "labels" ? [] : [...this.records.values()];
    for (const id of [...this.shown.keys()]) {
      if (!this.records.has(id) || !wanted.length) this.shown.delete(id);
    }
    for (const record of wanted) {
      const key = this.keyOf(record);
      const texture = this.textures.get(key);
      if (texture) this.show(record, key, texture);
      else if (!this.loading.has(key) && !this.failed.has(key)) void this.load(record, key);
    }
    // an old version stays on show (and loaded) until its replacement is there
    const kept = new Set([...wanted.map((record) => this.keyOf(record)), ...[...this.shown.values()].map((s) => s.key)]);
    for (const [key, texture] of this.textures) {
      if (kept.has(key)) continue;
      texture.dispose();
      (texture.image as ImageBitmap).close();
      this.textures.delete(key);
    }
    this.viewport.polygons.applyTextures();
    this.viewport.requestRender();
    this.listeners.forEach((listener) => listener());
  }

  private show(record: TextureRecord, key: string, texture: THREE.Texture): void {
    const face = { map: texture, uvOf: (p: Vec3) => textureUv(record, p) };
    this.shown.set(record.polygon, { key, version: record.version, kind: this.kind(), face });
  }

  private async load(record: TextureRecord, key: string): Promise<void> {
    const kind = this.kind();
    const project = this.project;
    this.loading.add(key);
    try {
      const blob = await this.api.textureImage(record.polygon, record.version, kind);
      // no colour conversion: the mask's false colours must reach the screen as the server made them
      const bitmap = await createImageBitmap(blob, { colorSpaceConversion: "none", premultiplyAlpha: "none" });
      const texture = new THREE.Texture(bitmap);
      texture.flipY = false; // row 0 is V = 0
      texture.colorSpace = THREE.SRGBColorSpace;
      if (kind === "mask") {
        // a texel's shot is a label: never blend two shots' colours into a third
        texture.magFilter = texture.minFilter = THREE.NearestFilter;
        texture.generateMipmaps = false;
      } else {
        texture.anisotropy = this.viewport.renderer.capabilities.getMaxAnisotropy();
      }
      texture.needsUpdate = true;
      if (project === this.project) this.textures.set(key, texture);
      else bitmap.close();
    } catch (error) {
      this.failed.add(key);
      const what = kind === "mask" ? "source mask" : "texture";
      this.report(`the ${what} of polygon ${record.polygon} did not load: ${(error as Error).message}`);
    } finally {
      this.loading.delete(key);
    }
    this.sync();
  }
}
