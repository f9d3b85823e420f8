/// <reference types="node" />
import { existsSync, readdirSync } from "node:fs";
import { resolve } from "node:path";
import { defineConfig } from "vite";

// Every page: the editor, and each benchmark page under bench/ (the shadow renderers' test beds).
const benchDir = resolve(__dirname, "bench");
const benchPages = existsSync(benchDir)
  ? Object.fromEntries(readdirSync(benchDir).filter((f) => f.endsWith(".html"))
      .map((f) => [`bench/${f.slice(0, -5)}`, resolve(benchDir, f)]))
  : {};

// Relative asset paths: the editor works wherever `snapwright serve` mounts web/dist.
export default defineConfig({
  base: "./",
  build: {
    outDir: "dist",
    emptyOutDir: true,
    chunkSizeWarningLimit: 1000,
    rollupOptions: { input: { index: resolve(__dirname, "index.html"), ...benchPages } },
  },
  server: { proxy: { "/api": { target: "http://127.0.0.1:8000", ws: true } } },
});
