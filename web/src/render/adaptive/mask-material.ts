// Lets a three.js lit material (standard, physical, Lambert, Phong) take its directional lights'
// direct light through the area light's screen-space shadow term: the area light is drawn as one
// DirectionalLight from its centre, dimmed per pixel by (1 − ψ). The mask must match the drawing
// buffer's size, so a fragment reads its own pixel.
import { ShaderChunk, type Material, type Texture } from "three";

const HOOK = "getDirectionalLightInfo( directionalLight, directLight );";

export interface MaskUniform {
  value: Texture | null;
}

export function receiveAreaShadow(material: Material, mask: MaskUniform): void {
  const lights = ShaderChunk.lights_fragment_begin;
  if (!lights.includes(HOOK)) throw new Error("three.js's lights_fragment_begin changed: the area shadow hook is gone");
  material.onBeforeCompile = (shader) => {
    shader.uniforms.uAreaShadowMask = mask;
    shader.fragmentShader = "uniform sampler2D uAreaShadowMask;\n" + shader.fragmentShader.replace(
      "#include <lights_fragment_begin>",
      lights.replace(HOOK, `${HOOK}\n\t\tdirectLight.color *= 1.0 - texelFetch( uAreaShadowMask, ivec2( gl_FragCoord.xy ), 0 ).r;`));
  };
  material.customProgramCacheKey = () => "area-shadow-mask";
  material.needsUpdate = true;
}
