// The history buffer (thesis 4.4): two viewport-sized RG32F targets swapped every frame, one written
// while the other is read. R holds the shadow value, G the linear view depth it was computed at, negated
// when moving objects were involved (so it is recomputed next frame and leaves no trail). Beside each, an
// RGBA8 target takes the shaded frame (the resolve shades as it writes, composite.ts) with, in alpha, the
// pixel's status: why it was recomputed, for the debug view (Fig. 4.1) and the statistics. One output
// fewer than a status target of its own; the canvas has no alpha, so the status never shows.
import { FloatType, NearestFilter, RGBAFormat, RGFormat, Texture, UnsignedByteType, WebGLRenderTarget } from "three";

/** Status values written by the resolve pass (the A channel of `status`). */
export const STATUS = { reused: 0, refreshed: 0.5, recomputed: 1 } as const;
/** An RG32F target (value, depth) with an RGBA8 colour attachment (index 1) beside it. */
export function shadedTarget(width: number, height: number): WebGLRenderTarget {
  const target = new WebGLRenderTarget(width, height, {
    count: 2, type: FloatType, format: RGFormat, minFilter: NearestFilter, magFilter: NearestFilter,
    depthBuffer: false, generateMipmaps: false,
  });
  const colour = target.textures[1];
  colour.type = UnsignedByteType;
  colour.format = RGBAFormat;
  return target;
}

export class HistoryBuffers {
  private readonly targets: [WebGLRenderTarget, WebGLRenderTarget];
  private index = 0;

  constructor(width: number, height: number) {
    this.targets = [shadedTarget(width, height), shadedTarget(width, height)];
  }

  /** the target this frame writes */
  get current(): WebGLRenderTarget { return this.targets[this.index]; }
  /** last frame's values and depths */
  get previous(): Texture { return this.targets[1 - this.index].textures[0]; }
  /** the target the latest frame wrote (after swap(): the one `previous` reads) */
  get latestTarget(): WebGLRenderTarget { return this.targets[1 - this.index]; }
  /** the values written by the latest frame */
  get latest(): Texture { return this.previous; }
  /** the latest frame's colour, with the status in alpha */
  get latestStatus(): Texture { return this.latestTarget.textures[1]; }

  swap(): void { this.index = 1 - this.index; }

  setSize(width: number, height: number): void { this.targets.forEach((t) => t.setSize(width, height)); }

  dispose(): void { this.targets.forEach((t) => t.dispose()); }
}
