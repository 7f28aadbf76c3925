/* entry.c: decoding one entry of T from the dense and sparse parts
 * (SPEC.md section 9). The BC1 rules and the log code are the shared ones of
 * radm/bc1.h and radm/logcode.h, so the CPU decode here is the number the
 * GPU that follows the file's bc1_decoder rule samples. */
#include "radm/container.h"

#include <assert.h>

#include "radm/bc1.h"
#include "radm/logcode.h"

float radm_decode_dense_with(const radm_asset *asset, uint32_t row, uint32_t col, uint32_t channel,
                             radm_bc1_decoder bc1_decoder)
{
    const radm_meta *m = &asset->meta;
    assert(row < m->matrix_size && col < m->matrix_size);
    assert(channel < m->channel_count);
    uint32_t ts = m->tile_size;
    uint32_t tx = col / ts, ty = row / ts;
    size_t bytes = 0;
    const uint8_t *blocks = radm_tile_blocks(asset, tx, ty, &bytes);
    if (!blocks) return 0.0f; /* an absent tile is all code 0 */
    uint32_t tw, th;
    radm_tile_extent(asset, tx, ty, &tw, &th);
    uint32_t x = col - tx * ts, y = row - ty * ts;
    uint64_t block = (uint64_t)(y / 4) * (tw / 4) + x / 4;
    uint8_t rgb[3];
    radm_bc1_decode_texel(blocks + block * 8, (radm_bc1_decoder)bc1_decoder, (y % 4) * 4 + x % 4, rgb);
    /* Grey files use the green code: its 6-bit endpoints are the finest. */
    uint8_t q = m->channel_count == 1 ? rgb[1] : rgb[channel];
    const radm_channel_params *cp = &m->channel[channel];
    return radm_logcode_decode(q, cp->vmax, cp->log_range);
}

float radm_decode_dense(const radm_asset *asset, uint32_t row, uint32_t col, uint32_t channel)
{
    return radm_decode_dense_with(asset, row, col, channel, (radm_bc1_decoder)asset->meta.bc1_decoder);
}

float radm_decode_sparse(const radm_asset *asset, uint32_t row, uint32_t col, uint32_t channel)
{
    const radm_meta *m = &asset->meta;
    assert(row < m->matrix_size && col < m->matrix_size);
    assert(channel < m->channel_count);
    if (!asset->has_sparse) return 0.0f;
    /* Columns are strictly increasing within a row: binary search. */
    uint32_t lo = asset->sparse_row_start[row], hi = asset->sparse_row_start[row + 1];
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        uint32_t c = asset->sparse_col[mid];
        if (c == col) return asset->sparse_value[(uint64_t)mid * m->channel_count + channel];
        if (c < col)
            lo = mid + 1;
        else
            hi = mid;
    }
    return 0.0f;
}

float radm_decode_entry(const radm_asset *asset, uint32_t row, uint32_t col, uint32_t channel)
{
    return radm_decode_dense(asset, row, col, channel) + radm_decode_sparse(asset, row, col, channel);
}
