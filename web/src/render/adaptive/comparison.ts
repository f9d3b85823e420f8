// The subdivision test (thesis §3.3.3 "Subdivision Evaluation", Figure 3.6), batched per level.
// A family is the quads tested together: the root alone, or the four children of a quad that
// failed, whose 3 × 3 sampling points give all four 0..4 sums in one pass (9 map lookups instead of
// 16), one per RGBA channel. The banding pass counts, per 16 × 16 block, the penumbra texels (1..3)
// whose 8-neighbourhood holds no other value, into the family's tile of a float atlas.
//
// Counting, not an occlusion query: WebGL2 queries only say whether any sample passed and answer a
// frame or more later, while subdivision needs the answer now, to render the next level in this
// frame. So the GPU reduces the failing texels 256-fold into block counts, and one `readPixels` of
// the atlas per level (at most four small synchronous reads a frame) brings them back to be summed
// per quad: exact counts, and therefore a tolerance of failing pixels (`allowedFailures`) as the
// paper's quality knob. (A GPU pass summing each tile to one texel was slower here: a single
// fragment looping over a tile runs serially in a software rasteriser.)
import {
  FloatType, NearestFilter, RGBAFormat, UnsignedByteType, Vector2, WebGLRenderTarget,
  type WebGLRenderer,
} from "three";
import { RECEIVER_GLSL, type ReceiverUniforms } from "./glsl";
import { readFloats, ScreenPass } from "./pass";

/** Texels per side of a counting block. */
const BLOCK = 16;
/** Families counted and read back together (a level of depth ≤ 4 has at most 16). */
const BATCH = 16;
const BATCH_COLUMNS = 4;

/** Quads tested in one pass: `layers` holds 4 corner layers (root) or a 3 × 3 grid (children). */
export interface Family {
  readonly layers: readonly number[];
}

const SUM_GLSL = RECEIVER_GLSL + /* glsl */ `
uniform int uLayers[9];
uniform int uSingle;
uniform vec2 uScale;
layout(location = 0) out vec4 outSum;
void main() {
  Receiver r = receiverAt(ivec2(gl_FragCoord.xy * uScale));
  if (!r.valid) { outSum = vec4(0.0); return; }
  if (uSingle == 1) {
    float s = shadowOf(r, uLayers[0], 1) + shadowOf(r, uLayers[1], 1) + shadowOf(r, uLayers[2], 1) + shadowOf(r, uLayers[3], 1);
    outSum = vec4(s / 4.0, 0.0, 0.0, 0.0);
    return;
  }
  // written out rather than looped into an array: a software rasteriser keeps them in registers
  float t0 = shadowOf(r, uLayers[0], 1), t1 = shadowOf(r, uLayers[1], 1), t2 = shadowOf(r, uLayers[2], 1);
  float t3 = shadowOf(r, uLayers[3], 1), t4 = shadowOf(r, uLayers[4], 1), t5 = shadowOf(r, uLayers[5], 1);
  float t6 = shadowOf(r, uLayers[6], 1), t7 = shadowOf(r, uLayers[7], 1), t8 = shadowOf(r, uLayers[8], 1);
  // child c covers grid cells (c % 2 .. c % 2 + 1, c / 2 .. c / 2 + 1)
  outSum = vec4(t0 + t1 + t3 + t4, t1 + t2 + t4 + t5, t3 + t4 + t6 + t7, t4 + t5 + t7 + t8) / 4.0;
}`;

/** Per channel, 1 where a texel of the sum target fails the banding test. Neighbours beyond the
 * edge are clamped onto it, so they count as equal, as if absent. */
export const BANDING_GLSL = /* glsl */ `
precision highp float;
uniform sampler2D uSum;
uniform ivec2 uSumSize;
vec4 sumAt(ivec2 t) { return floor(texelFetch(uSum, t, 0) * 4.0 + 0.5); }
vec4 sameAs(vec4 v, ivec2 t, int dx, int dy) {
  return vec4(equal(sumAt(clamp(t + ivec2(dx, dy), ivec2(0), uSumSize - 1)), v));
}
vec4 failing(ivec2 t) {
  vec4 v = sumAt(t);
  vec4 penumbra = step(0.5, v) * step(v, vec4(3.5));
  if (penumbra == vec4(0.0)) return penumbra;
  return penumbra * sameAs(v, t, -1, -1) * sameAs(v, t, 0, -1) * sameAs(v, t, 1, -1) * sameAs(v, t, -1, 0)
                  * sameAs(v, t, 1, 0) * sameAs(v, t, -1, 1) * sameAs(v, t, 0, 1) * sameAs(v, t, 1, 1);
}`;

const COUNT_GLSL = BANDING_GLSL + /* glsl */ `
uniform ivec2 uTileOrigin;
layout(location = 0) out vec4 outCount;
void main() {
  ivec2 block = ivec2(gl_FragCoord.xy) - uTileOrigin;
  vec4 count = vec4(0.0);
  for (int y = 0; y < ${BLOCK}; y++) {
    for (int x = 0; x < ${BLOCK}; x++) {
      ivec2 t = block * ${BLOCK} + ivec2(x, y);
      if (t.x < uSumSize.x && t.y < uSumSize.y) count += failing(t);
    }
  }
  outCount = count;
}`;

function target(width: number, height: number, float: boolean): WebGLRenderTarget {
  return new WebGLRenderTarget(width, height, {
    type: float ? FloatType : UnsignedByteType, format: RGBAFormat,
    minFilter: NearestFilter, magFilter: NearestFilter, depthBuffer: false,
  });
}

export class Comparison {
  /** The 0..4 sums of the last family drawn (the debug view shows it), RGBA8 as sum / 4. */
  readonly sums = target(1, 1, false);
  private readonly atlas = target(1, 1, true);
  private readonly sumPass: ScreenPass;
  private readonly countPass: ScreenPass;
  private readonly tile = new Vector2();

  constructor(shared: ReceiverUniforms) {
    this.sumPass = new ScreenPass({
      ...shared, uLayers: { value: new Int32Array(9) }, uSingle: { value: 1 }, uScale: { value: new Vector2(1, 1) },
    }, SUM_GLSL);
    this.countPass = new ScreenPass({
      uSum: { value: this.sums.texture }, uSumSize: { value: new Vector2() }, uTileOrigin: { value: new Vector2() },
    }, COUNT_GLSL);
  }

  /** The comparison target's size, and the G-buffer's (whose texels it samples). */
  setSize(width: number, height: number, gbufferWidth: number, gbufferHeight: number): void {
    if (this.sums.width !== width || this.sums.height !== height) {
      this.sums.setSize(width, height);
      this.tile.set(Math.ceil(width / BLOCK), Math.ceil(height / BLOCK));
      this.atlas.setSize(this.tile.x * BATCH_COLUMNS, this.tile.y * Math.ceil(BATCH / BATCH_COLUMNS));
    }
    (this.sumPass.uniforms.uScale.value as Vector2).set(gbufferWidth / width, gbufferHeight / height);
    (this.countPass.uniforms.uSumSize.value as Vector2).set(width, height);
  }

  /** Draw one family's sums into `sums` (RGBA: its children; R alone for the root). */
  drawSums(renderer: WebGLRenderer, family: Family): void {
    const layers = this.sumPass.uniforms.uLayers.value as Int32Array;
    layers.fill(0);
    layers.set(family.layers);
    this.sumPass.uniforms.uSingle.value = family.layers.length === 4 ? 1 : 0;
    this.sumPass.render(renderer, this.sums);
  }

  /** Failing texels per family and child (one count for the root). Waits for the GPU per batch. */
  countFailing(renderer: WebGLRenderer, families: readonly Family[]): number[][] {
    const result: number[][] = [];
    const { x: tileWidth, y: tileHeight } = this.tile;
    for (let start = 0; start < families.length; start += BATCH) {
      const batch = families.slice(start, start + BATCH);
      batch.forEach((family, k) => {
        this.drawSums(renderer, family);
        const origin = new Vector2((k % BATCH_COLUMNS) * tileWidth, Math.floor(k / BATCH_COLUMNS) * tileHeight);
        (this.countPass.uniforms.uTileOrigin.value as Vector2).copy(origin);
        this.atlas.viewport.set(origin.x, origin.y, tileWidth, tileHeight);
        this.countPass.render(renderer, this.atlas);
      });
      const rows = Math.ceil(batch.length / BATCH_COLUMNS) * tileHeight;
      const blocks = readFloats(renderer, this.atlas, 0, 0, this.atlas.width, rows);
      batch.forEach((family, k) => {
        const counts = [0, 0, 0, 0];
        const x0 = (k % BATCH_COLUMNS) * tileWidth, y0 = Math.floor(k / BATCH_COLUMNS) * tileHeight;
        for (let y = y0; y < y0 + tileHeight; y++) {
          for (let x = x0; x < x0 + tileWidth; x++) {
            for (let c = 0; c < 4; c++) counts[c] += blocks[4 * (y * this.atlas.width + x) + c];
          }
        }
        result.push(counts.slice(0, family.layers.length === 4 ? 1 : 4));
      });
    }
    return result;
  }

  dispose(): void {
    [this.sums, this.atlas].forEach((t) => t.dispose());
    [this.sumPass, this.countPass].forEach((p) => p.dispose());
  }
}
