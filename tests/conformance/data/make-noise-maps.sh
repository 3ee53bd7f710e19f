#!/bin/sh
# Writes the colour maps of the noise-* conformance scenes (256 lines "R G B").
# Run from this folder: sh make-noise-maps.sh
# noise-veins.map: dark red veins (low values) through tan to white.
awk 'BEGIN { for (i = 0; i < 256; i++) {
  t = i / 255
  if (t < 0.5) { s = t / 0.5; r = 90 + s * 130; g = 20 + s * 160; b = 20 + s * 120 }
  else { s = (t - 0.5) / 0.5; r = 220 + s * 35; g = 180 + s * 75; b = 140 + s * 115 }
  printf "%d %d %d\n", r, g, b } }' > noise-veins.map
# noise-terrain.map: deep blue, shore, green, brown, white in bands.
awk 'BEGIN { for (i = 0; i < 256; i++) {
  if (i < 90) { r = 10; g = 30 + i; b = 120 + i }
  else if (i < 100) { r = 200; g = 190; b = 120 }
  else if (i < 160) { r = 40 + (i - 100); g = 140 - (i - 100); b = 40 }
  else if (i < 210) { r = 120 + (i - 160); g = 90 + (i - 160) / 2; b = 50 }
  else { r = 240; g = 240; b = 245 }
  printf "%d %d %d\n", r, g, b } }' > noise-terrain.map
