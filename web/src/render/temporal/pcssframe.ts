// The PCSS baseline as a frame renderer: shadow map, G-buffer, then PCSS for every pixel (the shared pass,
// common/pcss-pass.ts), shaded in the same pass. The temporal renderer has the same shape, so benchmarks
// and tests drive both alike.
import { Camera, Scene, Texture, WebGLRenderTarget, WebGLRenderer } from "three";
import { GBuffer } from "../common/gbuffer";
import { PcssPass } from "../common/pcss-pass";
import { PcssOptions, PcssShadow } from "../pcss";
import { Presenter, SHADE_GLSL } from "./composite";
import { shadedTarget } from "./history";

/** Renders one frame's soft-shadow values into `shadow` (R: visibility, G: linear view depth). */
export interface ShadowRenderer {
  readonly pcss: PcssShadow;
  readonly gbuffer: GBuffer;
  readonly shadow: Texture;
  /** per pixel, in alpha, why it was (re)computed this frame (history.STATUS); null: every pixel is */
  readonly status: Texture | null;
  render(renderer: WebGLRenderer, scene: Scene, camera: Camera): void;
  /** copy the latest frame, shaded, to the canvas */
  present(renderer: WebGLRenderer): void;
  setSize(width: number, height: number): void;
  dispose(): void;
}

/** visibility and the view depth, as the history buffer holds them, and the shaded colour */
const VALUE_DEPTH_COLOUR = {
  declarations: `layout(location = 1) out vec4 color;\n${SHADE_GLSL}`,
  surface: "result = vec4(visibility, surface.w, 0.0, 0.0); color = shade(surface.xyz, normal, visibility);",
  none: "result = vec4(1.0, 0.0, 0.0, 0.0); color = SKY;",
};

export class PcssRenderer implements ShadowRenderer {
  readonly pcss: PcssShadow;
  readonly gbuffer: GBuffer;
  readonly status = null;
  private readonly target: WebGLRenderTarget;
  private readonly pass: PcssPass;
  private readonly presenter = new Presenter();

  constructor(width: number, height: number, options: PcssOptions) {
    this.pcss = new PcssShadow(options);
    this.gbuffer = new GBuffer(width, height);
    this.target = shadedTarget(width, height);
    this.pass = new PcssPass(this.pcss, { gPosition: { value: this.gbuffer.position }, gNormal: { value: this.gbuffer.normal } },
      VALUE_DEPTH_COLOUR, { lightPosition: { value: this.pcss.camera.position } });
  }

  get shadow(): Texture { return this.target.textures[0]; }

  render(renderer: WebGLRenderer, scene: Scene, camera: Camera): void {
    this.pcss.render(renderer, scene);
    this.gbuffer.render(renderer, scene, camera);
    this.pass.render(renderer, this.target);
  }

  present(renderer: WebGLRenderer): void { this.presenter.render(renderer, this.target.textures[1]); }

  setSize(width: number, height: number): void {
    this.gbuffer.setSize(width, height);
    this.target.setSize(width, height);
  }

  dispose(): void {
    [this.pcss, this.gbuffer, this.target, this.pass, this.presenter].forEach((d) => d.dispose());
  }
}
