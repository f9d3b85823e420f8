import { defineConfig } from "vite";

// Relative asset paths: the editor works wherever `snapwright serve` mounts web/dist.
export default defineConfig({
  base: "./",
  build: { outDir: "dist", emptyOutDir: true, chunkSizeWarningLimit: 1000 },
  server: { proxy: { "/api": { target: "http://127.0.0.1:8000", ws: true } } },
});
