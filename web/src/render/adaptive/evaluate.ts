// The shadow term ψ per camera pixel from n weighted maps (thesis §3.3.4), into a float target
// (R: ψ, 0 lit … 1 shadowed; A: 1 where a surface was drawn). Two ways, as the thesis compares:
// "array" samples every layer of the texture array in one pass; "accumulate" renders one pass per
// map into a ping-ponged accumulation buffer (the G-buffer plays the role of the depth pre-pass).
import { FloatType, NearestFilter, RGBAFormat, WebGLRenderTarget, type Texture, type WebGLRenderer } from "three";
import { RECEIVER_GLSL, type ReceiverUniforms } from "./glsl";
import { ScreenPass } from "./pass";

export type EvaluationMode = "array" | "accumulate";

const ARRAY_GLSL = RECEIVER_GLSL + /* glsl */ `
uniform int uCount;
uniform int uPcf;
layout(location = 0) out vec4 outShadow;
void main() {
  Receiver r = receiverAt(ivec2(gl_FragCoord.xy));
  if (!r.valid) { outShadow = vec4(0.0); return; }
  float psi = 0.0;
  for (int i = 0; i < uCount; i++) {
    vec4 entry = sampleEntry(i);
    psi += entry.z * hardShadow(r, entry.xy, i, uPcf);
  }
  outShadow = vec4(psi, 0.0, 0.0, 1.0);
}`;

const ACCUMULATE_GLSL = RECEIVER_GLSL + /* glsl */ `
uniform sampler2D uPrevious;
uniform int uLayer;
uniform int uPcf;
layout(location = 0) out vec4 outShadow;
void main() {
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  Receiver r = receiverAt(pixel);
  if (!r.valid) { outShadow = vec4(0.0); return; }
  vec4 entry = sampleEntry(uLayer);
  outShadow = vec4(texelFetch(uPrevious, pixel, 0).r + entry.z * hardShadow(r, entry.xy, uLayer, uPcf), 0.0, 0.0, 1.0);
}`;

function floatTarget(): WebGLRenderTarget {
  return new WebGLRenderTarget(1, 1, { type: FloatType, format: RGBAFormat, minFilter: NearestFilter, magFilter: NearestFilter, depthBuffer: false });
}

export class Evaluation {
  /** Holds ψ after `render`. */
  result = floatTarget();
  private spare = floatTarget();
  private readonly arrayPass: ScreenPass;
  private readonly accumulatePass: ScreenPass;

  constructor(shared: ReceiverUniforms) {
    this.arrayPass = new ScreenPass({ ...shared, uCount: { value: 0 }, uPcf: { value: 1 } }, ARRAY_GLSL);
    this.accumulatePass = new ScreenPass({
      ...shared, uPrevious: { value: null }, uLayer: { value: 0 }, uPcf: { value: 1 },
    }, ACCUMULATE_GLSL);
  }

  setSize(width: number, height: number): void {
    this.result.setSize(width, height);
    this.spare.setSize(width, height);
  }

  get texture(): Texture {
    return this.result.texture;
  }

  /** ψ from the first `count` layers (their weights in the sample table), k × k PCF when pcf > 1. */
  render(renderer: WebGLRenderer, count: number, mode: EvaluationMode, pcf: number): void {
    if (mode === "array") {
      this.arrayPass.uniforms.uCount.value = count;
      this.arrayPass.uniforms.uPcf.value = pcf;
      this.arrayPass.render(renderer, this.result);
      return;
    }
    const uniforms = this.accumulatePass.uniforms;
    uniforms.uPcf.value = pcf;
    renderer.setRenderTarget(this.spare);
    renderer.setClearColor(0x000000, 0);
    renderer.clear(true, false, false);
    for (let layer = 0; layer < count; layer++) {
      uniforms.uPrevious.value = this.spare.texture;
      uniforms.uLayer.value = layer;
      this.accumulatePass.render(renderer, this.result);
      [this.result, this.spare] = [this.spare, this.result];
    }
    [this.result, this.spare] = [this.spare, this.result]; // the last pass wrote into (now) spare
  }

  dispose(): void {
    [this.result, this.spare].forEach((t) => t.dispose());
    [this.arrayPass, this.accumulatePass].forEach((p) => p.dispose());
  }
}
