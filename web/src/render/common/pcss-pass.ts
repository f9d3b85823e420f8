// PCSS (render/pcss.ts, 64 blocker + 64 filter samples by default) for every pixel of a G-buffer
// (common/gbuffer.ts) in one full-screen pass: the temporal renderer's baseline and the adaptive
// renderer's single-sample comparison (thesis Fig. 3.7). Each says what a pixel writes: GLSL statements
// that see `visibility` (1 lit, 0 umbra), `surface` and `normal` (the G-buffer's texels), and ones for
// pixels without a surface; `declarations` adds outputs (beside `result`, location 0) and uniforms.
import type { RawShaderMaterial, Texture, WebGLRenderTarget, WebGLRenderer } from "three";
import type { PcssShadow } from "../pcss";
import { FullscreenPass, screenMaterial } from "./fullscreen";

export interface PcssOutput {
  declarations?: string;
  /** statements run where a surface was drawn */
  surface: string;
  /** statements run where none was */
  none: string;
}

const FRAGMENT = (pcss: PcssShadow, output: PcssOutput) => /* glsl */ `
precision highp float;
${pcss.glsl}
uniform sampler2D gPosition;
uniform sampler2D gNormal;
layout(location = 0) out vec4 result;
${output.declarations ?? ""}
void main() {
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  vec4 surface = texelFetch(gPosition, pixel, 0);
  if (surface.w <= 0.0) { ${output.none} return; }
  vec3 normal = texelFetch(gNormal, pixel, 0).xyz;
  float visibility = pcssShadow(surface.xyz, normal);
  ${output.surface}
}`;

export class PcssPass {
  private readonly fullscreen = new FullscreenPass();
  private readonly material: RawShaderMaterial;

  /** `gbuffer` may be value objects shared with other passes (set once, read by all). */
  constructor(pcss: PcssShadow, gbuffer: { gPosition: { value: Texture | null }; gNormal: { value: Texture | null } },
    output: PcssOutput, uniforms: Record<string, { value: unknown }> = {}) {
    this.material = screenMaterial(FRAGMENT(pcss, output), { ...pcss.uniforms, ...gbuffer, ...uniforms });
  }

  /** PCSS of the last rendered shadow map (pcss.render) into `target`, every pixel. */
  render(renderer: WebGLRenderer, target: WebGLRenderTarget | null): void {
    this.fullscreen.render(renderer, this.material, target);
  }

  dispose(): void {
    this.fullscreen.dispose();
    this.material.dispose();
  }
}
