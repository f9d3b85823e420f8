// window.__snapwrightTexture: what the texturing end-to-end test reads (beside window.__snapwright).
import type { Vec3 } from "./api";
import type { Viewport } from "./scene";
import type { TextureBrush } from "./texturebrush";
import type { SurfaceColouring, TextureLayer } from "./texturelayer";

export interface TextureTestHook {
  /** Per textured polygon, the version and kind of the image it shows. */
  shown(): Record<number, { version: number; kind: "image" | "mask" }>;
  /** Whether every textured polygon shows its current version in the current colouring. */
  settled(): boolean;
  colouring(): SurfaceColouring;
  /** Textures the renderer holds on the GPU (three's count: uploaded and not disposed). */
  gpuTextures(): number;
  brush(): { active: boolean; radius: number; shot: number | null; target: number | null; sources: number[];
    sending: number; stroke: Vec3[]; pointer: string };
}

declare global {
  interface Window { __snapwrightTexture?: TextureTestHook }
}

export function installTextureTestHook(layer: TextureLayer, brush: TextureBrush, viewport: Viewport): void {
  window.__snapwrightTexture = {
    shown: () => layer.state(),
    settled: () => layer.settled(),
    colouring: () => layer.colouring,
    gpuTextures: () => viewport.renderer.info.memory.textures,
    brush: () => ({ active: brush.active, radius: brush.radius, shot: brush.paintShot(), target: brush.target(),
      sources: brush.sources?.shots.map((source) => source.shot) ?? [], sending: brush.sending, stroke: brush.strokePoints(),
      pointer: brush.lastPointerType }),
  };
}
