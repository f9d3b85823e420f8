// The PCSS baseline as a frame renderer: shadow map, G-buffer, then PCSS for every pixel. The temporal
// renderer has the same shape, so benchmarks and tests drive both alike.
import { Camera, FloatType, NearestFilter, RGFormat, Scene, Texture, WebGLRenderTarget, WebGLRenderer } from "three";
import { PcssOptions, PcssShadow } from "../pcss";
import { FullscreenPass, screenMaterial } from "./fullscreen";
import { GBuffer } from "./gbuffer";

/** Renders one frame's soft-shadow values into `shadow` (R: visibility, G: linear view depth). */
export interface ShadowRenderer {
  readonly pcss: PcssShadow;
  readonly gbuffer: GBuffer;
  readonly shadow: Texture;
  /** per pixel, why it was (re)computed this frame (history.STATUS); null: every pixel is */
  readonly status: Texture | null;
  render(renderer: WebGLRenderer, scene: Scene, camera: Camera): void;
  setSize(width: number, height: number): void;
  dispose(): void;
}

const FRAGMENT = (pcss: PcssShadow) => /* glsl */ `
precision highp float;
${pcss.glsl}
uniform sampler2D gPosition;
uniform sampler2D gNormal;
layout(location = 0) out vec2 shadow;
void main() {
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  vec4 surface = texelFetch(gPosition, pixel, 0);
  if (surface.w <= 0.0) { shadow = vec2(1.0, 0.0); return; }
  shadow = vec2(pcssShadow(surface.xyz, texelFetch(gNormal, pixel, 0).xyz), surface.w);
}`;

export class PcssRenderer implements ShadowRenderer {
  readonly pcss: PcssShadow;
  readonly gbuffer: GBuffer;
  readonly status = null;
  private readonly target: WebGLRenderTarget;
  private readonly fullscreen = new FullscreenPass();
  private readonly material;

  constructor(width: number, height: number, options: PcssOptions) {
    this.pcss = new PcssShadow(options);
    this.gbuffer = new GBuffer(width, height);
    this.target = new WebGLRenderTarget(width, height, {
      type: FloatType, format: RGFormat, minFilter: NearestFilter, magFilter: NearestFilter, depthBuffer: false,
    });
    this.material = screenMaterial(FRAGMENT(this.pcss), {
      ...this.pcss.uniforms, gPosition: { value: this.gbuffer.position }, gNormal: { value: this.gbuffer.normal },
    });
  }

  get shadow(): Texture { return this.target.texture; }

  render(renderer: WebGLRenderer, scene: Scene, camera: Camera): void {
    this.pcss.render(renderer, scene);
    this.gbuffer.render(renderer, scene, camera);
    this.fullscreen.render(renderer, this.material, this.target);
  }

  setSize(width: number, height: number): void {
    this.gbuffer.setSize(width, height);
    this.target.setSize(width, height);
  }

  dispose(): void {
    [this.pcss, this.gbuffer, this.target, this.fullscreen, this.material].forEach((d) => d.dispose());
  }
}
