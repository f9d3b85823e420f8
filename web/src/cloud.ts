// The point cloud as THREE.Points, fetched within a point budget, coloured by segment, RGB or height.
import * as THREE from "three";
import type { Api, CloudInfo } from "./api";

export type CloudColoring = "segment" | "rgb" | "height";
const DEFAULT_BUDGET = 1_000_000; // points; the server subsamples larger clouds

export class CloudLayer {
  readonly points: THREE.Points;
  private positions: Float32Array = new Float32Array();
  private labels: Int32Array = new Int32Array();
  private rgb: Uint8Array | null = null;

  constructor() {
    const material = new THREE.PointsMaterial({ size: 2, sizeAttenuation: false, vertexColors: true });
    this.points = new THREE.Points(new THREE.BufferGeometry(), material);
    this.points.frustumCulled = false;
  }

  /** Fetch the cloud's buffers (the server picks the same subset for each); `shift` moves them
   * from the cloud's offset into the scene's frame. */
  async load(api: Api, info: CloudInfo, shift: THREE.Vector3, budget = DEFAULT_BUDGET): Promise<void> {
    if (!info.points) return;
    const [points, labels, colors] = await Promise.all([
      api.cloudBuffer("points", budget),
      api.cloudBuffer("labels", budget),
      info.colors ? api.cloudBuffer("colors", budget) : Promise.resolve(null),
    ]);
    this.positions = new Float32Array(points);
    this.labels = new Int32Array(labels);
    this.rgb = colors ? new Uint8Array(colors) : null;
    const geometry = this.points.geometry;
    geometry.setAttribute("position", new THREE.BufferAttribute(this.positions, 3));
    geometry.computeBoundingBox();
    this.points.position.copy(shift);
    this.color("segment"); // the toolbar's default; segments are what edits act on
  }

  color(coloring: CloudColoring): void {
    const count = this.labels.length;
    if (count === 0) return;
    const colors = new Float32Array(count * 3);
    const color = new THREE.Color();
    const box = this.points.geometry.boundingBox;
    const [low, high] = box ? [box.min.z, box.max.z] : [0, 1];
    for (let i = 0; i < count; i++) {
      if (coloring === "rgb" && this.rgb) {
        color.setRGB(this.rgb[3 * i] / 255, this.rgb[3 * i + 1] / 255, this.rgb[3 * i + 2] / 255, THREE.SRGBColorSpace);
      } else if (coloring === "height") {
        color.setHSL(0.66 * (1 - (this.positions[3 * i + 2] - low) / Math.max(high - low, 1e-9)), 0.8, 0.5);
      } else {
        segmentColor(this.labels[i], color);
      }
      colors.set([color.r, color.g, color.b], 3 * i);
    }
    this.points.geometry.setAttribute("color", new THREE.BufferAttribute(colors, 3));
  }
}

/** A stable, well-spread hue per segment (golden-ratio steps); unclaimed points are grey. */
function segmentColor(segment: number, target: THREE.Color): void {
  if (segment < 0) target.setRGB(0.45, 0.45, 0.45);
  else target.setHSL((segment * 0.618034) % 1, 0.65, 0.55);
}
