/* The synthetic test pattern: a pure function of (width, height, index). */
#include "quamo/image.h"

void quamo_image_pattern(uint32_t width, uint32_t height, int64_t index, uint8_t *rgb)
{
    static const uint8_t bars[8][3] = {{235, 235, 235}, {235, 235, 16}, {16, 235, 235},
                                       {16, 235, 16},   {235, 16, 235}, {235, 16, 16},
                                       {16, 16, 235},   {16, 16, 16}};
    uint64_t i = (uint64_t)index;
    uint32_t box = height / 6 ? height / 6 : 1;
    uint32_t bx = (uint32_t)((i * 4) % width), by = height / 2;
    uint32_t line = (uint32_t)((i * 2) % height);
    for (uint32_t y = 0; y < height; y++) {
        uint8_t *row = rgb + (size_t)y * width * 3;
        for (uint32_t x = 0; x < width; x++) {
            const uint8_t *c = bars[(uint64_t)x * 8 / width];
            uint8_t px[3] = {c[0], c[1], c[2]};
            uint32_t dx = (x + width - bx) % width; /* the box wraps around */
            if (dx < box && y >= by && y < by + box) px[0] = px[1] = px[2] = 255;
            if (y == line || (line + 1 < height && y == line + 1)) {
                px[0] = 0;
                px[1] = 0;
                px[2] = (uint8_t)(128 + (x & 127));
            }
            uint32_t cx = x / 8, cy = y / 8;
            if (cy == 0 && cx < 16) { /* the index in binary: bit 0 leftmost */
                uint8_t v = (i >> cx) & 1 ? 255 : 0;
                px[0] = px[1] = px[2] = v;
            }
            row[3 * x] = px[0];
            row[3 * x + 1] = px[1];
            row[3 * x + 2] = px[2];
        }
    }
}
