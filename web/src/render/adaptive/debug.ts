// The debug view: a quad's comparison target colour-coded as in the thesis's Figure 3.6 (0 or 4
// black, 1 red, 2 green, 3 blue; texels failing the banding test yellow), and the chosen sampling
// points on the light, coloured by the depth they were added at.
import { Vector2, type WebGLRenderer } from "three";
import { BANDING_GLSL, type Comparison, type Family } from "./comparison";
import { ScreenPass } from "./pass";
import type { SamplePoint } from "../arealight";

const COLOUR_GLSL = BANDING_GLSL + /* glsl */ `
uniform vec2 uViewSize;
layout(location = 0) out vec4 outColour;
void main() {
  ivec2 t = ivec2(gl_FragCoord.xy * vec2(uSumSize) / uViewSize);
  float v = sumAt(t).r;
  vec3 colour = v == 1.0 ? vec3(1.0, 0.0, 0.0) : v == 2.0 ? vec3(0.0, 1.0, 0.0) : v == 3.0 ? vec3(0.0, 0.0, 1.0) : vec3(0.0);
  if (failing(t).r > 0.0) colour = vec3(1.0, 1.0, 0.0);
  outColour = vec4(colour, 1.0);
}`;

export class ComparisonView {
  private readonly pass: ScreenPass;

  constructor(private readonly comparison: Comparison) {
    this.pass = new ScreenPass({
      uSum: { value: comparison.sums.texture }, uSumSize: { value: new Vector2() }, uViewSize: { value: new Vector2() },
    }, COLOUR_GLSL);
  }

  /** Draw `family`'s comparison target (its first channel) to the canvas. */
  draw(renderer: WebGLRenderer, family: Family): void {
    this.comparison.drawSums(renderer, family);
    const sums = this.comparison.sums;
    (this.pass.uniforms.uSumSize.value as Vector2).set(sums.width, sums.height);
    renderer.getDrawingBufferSize(this.pass.uniforms.uViewSize.value as Vector2);
    this.pass.render(renderer, null);
  }

  dispose(): void {
    this.pass.dispose();
  }
}

const DEPTH_COLOURS = ["#ffffff", "#ff5050", "#50d050", "#5090ff", "#ffd040"];

/** The light rectangle with its sampling points, on a 2D canvas. */
export function drawSamplePoints(canvas: HTMLCanvasElement, points: readonly SamplePoint[]): void {
  const context = canvas.getContext("2d")!;
  const margin = 8;
  const side = Math.min(canvas.width, canvas.height) - 2 * margin;
  context.clearRect(0, 0, canvas.width, canvas.height);
  context.strokeStyle = "#888";
  context.strokeRect(margin, margin, side, side);
  for (const point of points) {
    context.fillStyle = DEPTH_COLOURS[Math.min(point.depth, DEPTH_COLOURS.length - 1)];
    context.beginPath();
    context.arc(margin + point.u * side, margin + (1 - point.v) * side, 2.5, 0, 2 * Math.PI);
    context.fill();
  }
}
