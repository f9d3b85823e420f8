// The history buffer (thesis 4.4): two viewport-sized RG32F targets swapped every frame, one written
// while the other is read. R holds the shadow value, G the linear view depth it was computed at, negated
// when moving objects were involved (so it is recomputed next frame and leaves no trail). Beside each,
// an 8-bit status target says why a pixel was recomputed, for the debug view (Fig. 4.1).
import { FloatType, NearestFilter, RGFormat, RedFormat, Texture, UnsignedByteType, WebGLRenderTarget } from "three";

/** Status values written by the resolve pass (the R channel of `status`). */
export const STATUS = { reused: 0, refreshed: 0.5, recomputed: 1 } as const;

function historyTarget(width: number, height: number): WebGLRenderTarget {
  const target = new WebGLRenderTarget(width, height, {
    count: 2, type: FloatType, format: RGFormat, minFilter: NearestFilter, magFilter: NearestFilter,
    depthBuffer: false, generateMipmaps: false,
  });
  const status = target.textures[1];
  status.type = UnsignedByteType;
  status.format = RedFormat;
  return target;
}

export class HistoryBuffers {
  private readonly targets: [WebGLRenderTarget, WebGLRenderTarget];
  private index = 0;

  constructor(width: number, height: number) {
    this.targets = [historyTarget(width, height), historyTarget(width, height)];
  }

  /** the target this frame writes */
  get current(): WebGLRenderTarget { return this.targets[this.index]; }
  /** last frame's values and depths */
  get previous(): Texture { return this.targets[1 - this.index].textures[0]; }
  /** the values written by the latest frame (after swap(): what `previous` reads) */
  get latest(): Texture { return this.previous; }
  get latestStatus(): Texture { return this.targets[1 - this.index].textures[1]; }

  swap(): void { this.index = 1 - this.index; }

  setSize(width: number, height: number): void { this.targets.forEach((t) => t.setSize(width, height)); }

  dispose(): void { this.targets.forEach((t) => t.dispose()); }
}
