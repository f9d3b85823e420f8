// PCSS (64 blocker / 64 filter samples, render/pcss.ts) from the light's centre as the
// single-sample comparison (thesis Figure 3.7): the shared PCSS pass (common/pcss-pass.ts) over the same
// G-buffer, ψ = 1 − visibility out, so its result lands where the multi-map evaluation's does and is
// compared alike.
import { MathUtils, type Scene, type WebGLRenderer, type WebGLRenderTarget } from "three";
import { PcssPass } from "../common/pcss-pass";
import { PcssShadow } from "../pcss";
import type { ReceiverUniforms } from "./glsl";
import type { AreaLight } from "./light";

const PSI = { surface: "result = vec4(1.0 - visibility, 0.0, 0.0, 1.0);", none: "result = vec4(0.0);" };

export class PcssComparison {
  private pcss: PcssShadow | null = null;
  private pass: PcssPass | null = null;

  constructor(private readonly shared: ReceiverUniforms) {}

  /** ψ by PCSS for a square light of the area light's area; `tan` is the half-angle's tangent to
   * cover, [near, far] the depth range (the area light's maps' fit). */
  render(renderer: WebGLRenderer, scene: Scene, light: AreaLight, tan: number, near: number, far: number,
         target: WebGLRenderTarget): void {
    const radius = Math.sqrt(light.width * light.height) / 2;
    if (!this.pcss || this.pcss.lightRadius !== radius) {
      this.dispose();
      this.pcss = new PcssShadow({ lightRadius: radius, blockerSamples: 64, filterSamples: 64, mapSize: 1024 });
      this.pass = new PcssPass(this.pcss, { gPosition: this.shared.uPosition, gNormal: this.shared.uNormal }, PSI);
    }
    const camera = this.pcss.camera;
    camera.position.copy(light.position);
    camera.quaternion.copy(light.quaternion);
    camera.fov = MathUtils.radToDeg(2 * Math.atan(tan));
    camera.near = near;
    camera.far = far;
    this.pcss.render(renderer, scene);
    this.pass!.render(renderer, target);
  }

  dispose(): void {
    this.pcss?.dispose();
    this.pass?.dispose();
    this.pcss = null;
    this.pass = null;
  }
}
