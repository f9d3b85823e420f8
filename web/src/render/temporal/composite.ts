// Shades the G-buffer with a frame's shadow values onto the canvas; the debug view tints the pixels whose
// shadow was recomputed this frame red and the refreshed ones yellow (as the paper's Fig. 4.1).
import { Vector3, WebGLRenderer } from "three";
import { FullscreenPass, screenMaterial } from "./fullscreen";
import { STATUS } from "./history";
import { ShadowRenderer } from "./pcssframe";

const FRAGMENT = /* glsl */ `
precision highp float;
uniform sampler2D gPosition;
uniform sampler2D gNormal;
uniform sampler2D shadowMap;
uniform sampler2D statusMap;
uniform bool debugView;
uniform vec3 lightPosition;
layout(location = 0) out vec4 color;
void main() {
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  vec4 surface = texelFetch(gPosition, pixel, 0);
  if (surface.w <= 0.0) { color = vec4(0.62, 0.72, 0.85, 1.0); return; }
  vec3 n = texelFetch(gNormal, pixel, 0).xyz;
  float lambert = max(dot(n, normalize(lightPosition - surface.xyz)), 0.0);
  vec3 c = vec3(0.8) * (0.25 + 0.75 * lambert * texelFetch(shadowMap, pixel, 0).r);
  if (debugView) {
    float status = texelFetch(statusMap, pixel, 0).r;
    if (status > ${((STATUS.refreshed + STATUS.recomputed) / 2).toFixed(2)}) c = mix(c, vec3(1.0, 0.0, 0.0), 0.65);
    else if (status > ${(STATUS.refreshed / 2).toFixed(2)}) c = mix(c, vec3(1.0, 0.85, 0.0), 0.5);
  }
  color = vec4(pow(c, vec3(1.0 / 2.2)), 1.0);
}`;

export class Compositor {
  private readonly fullscreen = new FullscreenPass();
  private readonly material = screenMaterial(FRAGMENT, {
    gPosition: { value: null }, gNormal: { value: null }, shadowMap: { value: null }, statusMap: { value: null },
    debugView: { value: false }, lightPosition: { value: new Vector3() },
  });

  /** Draw `frame` to the canvas; `debug` needs a renderer with a status (the temporal one). */
  render(renderer: WebGLRenderer, frame: ShadowRenderer, debug = false): void {
    const u = this.material.uniforms;
    u.gPosition.value = frame.gbuffer.position;
    u.gNormal.value = frame.gbuffer.normal;
    u.shadowMap.value = frame.shadow;
    u.statusMap.value = frame.status ?? frame.shadow;
    u.debugView.value = debug && frame.status !== null;
    (u.lightPosition.value as Vector3).copy(frame.pcss.camera.position);
    this.fullscreen.render(renderer, this.material, null);
  }

  dispose(): void {
    this.fullscreen.dispose();
    this.material.dispose();
  }
}
