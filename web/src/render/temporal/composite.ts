// What a frame shows: Lambert shading × shadow. The shadow passes shade as they write the shadow value
// (SHADE_GLSL, into a colour attachment that a Presenter copies to the canvas), which saves a full-screen
// pass that would fetch the G-buffer and the shadow again. The debug view (Compositor) is a pass of its
// own: it tints the pixels whose shadow was recomputed this frame red and the refreshed ones yellow (as
// the paper's Fig. 4.1).
import { Texture, Vector3, WebGLRenderer } from "three";
import { FullscreenPass, screenMaterial } from "../common/fullscreen";
import { STATUS } from "./history";
import type { ShadowRenderer } from "./pcssframe";

/** `shade(position, normal, shadow)`: the display colour (gamma 2.2) of a surface point; SKY elsewhere. */
export const SHADE_GLSL = /* glsl */ `
uniform vec3 lightPosition;
const vec4 SKY = vec4(0.62, 0.72, 0.85, 1.0);
vec3 shadeLinear(vec3 position, vec3 normal, float shadow) {
  float lambert = max(dot(normal, normalize(lightPosition - position)), 0.0);
  return vec3(0.8) * (0.25 + 0.75 * lambert * shadow);
}
vec4 display(vec3 linear) { return vec4(pow(linear, vec3(1.0 / 2.2)), 1.0); }
vec4 shade(vec3 position, vec3 normal, float shadow) { return display(shadeLinear(position, normal, shadow)); }`;

// the colour, opaque: the temporal renderer keeps a pixel's status in alpha, and the canvas has an alpha channel
const PRESENT_FRAGMENT = /* glsl */ `
precision highp float;
uniform sampler2D colour;
layout(location = 0) out vec4 color;
void main() { color = vec4(texelFetch(colour, ivec2(gl_FragCoord.xy), 0).rgb, 1.0); }`;

/**
 * Copies a shaded frame to the canvas as a screen pass. Not a blitFramebuffer and an alpha-only clear:
 * under SwiftShader a blit runs on one thread (the queue's), a draw on all of them (measured: about 3 ms
 * a frame less on that one thread, 640x360, for about 2.6 ms more CPU spread over the workers).
 */
export class Presenter {
  private readonly fullscreen = new FullscreenPass();
  private readonly material = screenMaterial(PRESENT_FRAGMENT, { colour: { value: null } });

  render(renderer: WebGLRenderer, colour: Texture): void {
    this.material.uniforms.colour.value = colour;
    this.fullscreen.render(renderer, this.material, null);
  }

  dispose(): void {
    this.fullscreen.dispose();
    this.material.dispose();
  }
}

const DEBUG_FRAGMENT = /* glsl */ `
precision highp float;
${SHADE_GLSL}
uniform sampler2D gPosition;
uniform sampler2D gNormal;
uniform sampler2D shadowMap;
uniform sampler2D statusMap;
uniform bool hasStatus;
layout(location = 0) out vec4 color;
void main() {
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  vec4 surface = texelFetch(gPosition, pixel, 0);
  if (surface.w <= 0.0) { color = SKY; return; }
  vec3 c = shadeLinear(surface.xyz, texelFetch(gNormal, pixel, 0).xyz, texelFetch(shadowMap, pixel, 0).r);
  float status = hasStatus ? texelFetch(statusMap, pixel, 0).a : 0.0;
  if (status > ${((STATUS.refreshed + STATUS.recomputed) / 2).toFixed(2)}) c = mix(c, vec3(1.0, 0.0, 0.0), 0.65);
  else if (status > ${(STATUS.refreshed / 2).toFixed(2)}) c = mix(c, vec3(1.0, 0.85, 0.0), 0.5);
  color = display(c);
}`;

export class Compositor {
  private readonly fullscreen = new FullscreenPass();
  private readonly material = screenMaterial(DEBUG_FRAGMENT, {
    gPosition: { value: null }, gNormal: { value: null }, shadowMap: { value: null }, statusMap: { value: null },
    hasStatus: { value: false }, lightPosition: { value: new Vector3() },
  });

  /** Draw `frame` to the canvas with the recomputed and refreshed pixels tinted (where it has a status). */
  render(renderer: WebGLRenderer, frame: ShadowRenderer): void {
    const u = this.material.uniforms;
    u.gPosition.value = frame.gbuffer.position;
    u.gNormal.value = frame.gbuffer.normal;
    u.shadowMap.value = frame.shadow;
    u.statusMap.value = frame.status ?? frame.shadow;
    u.hasStatus.value = frame.status !== null;
    (u.lightPosition.value as Vector3).copy(frame.pcss.camera.position);
    this.fullscreen.render(renderer, this.material, null);
  }

  dispose(): void {
    this.fullscreen.dispose();
    this.material.dispose();
  }
}
