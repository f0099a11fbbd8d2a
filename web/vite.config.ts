import { fileURLToPath } from 'node:url';
import { defineConfig } from 'vitest/config';

// The Python package serves the built cockpit at `/` and the WebSocket at `/twin`
// on the same host and port (docs/protocol.md).
const outDir = fileURLToPath(new URL('../src/geeros/server/static/', import.meta.url));

export default defineConfig({
  base: './',
  build: {
    outDir,
    emptyOutDir: true,
    target: 'es2022',
    chunkSizeWarningLimit: 1200,
    sourcemap: false,
  },
  server: {
    proxy: {
      // `npm run dev` against a running `geeros serve` (default port 9090).
      '/twin': { target: 'ws://127.0.0.1:9090', ws: true },
    },
  },
  test: {
    include: ['test/**/*.test.ts'],
    environment: 'node',
  },
});
