/* Hit and miss cells of one laser scan in C: the kernel behind bim_map_merge.scan_native.
 *
 * Computes the same cell SETS as inverse_sensor_model.scan_cells_loop (its reference), from
 * the beam geometry inverse_sensor_model._beam_geometry returns (cell coordinates: metres /
 * resolution from the grid origin, so cell (c, r) covers [c, c+1) x [r, r+1)):
 *
 * - a return beam hits the cell its end (ex, ey) lies in;
 * - every beam misses every cell its cleared part, from the start (sx, sy) to (mx, my), passes
 *   through, start and end cells included: raycasting.traverse_loop, same arithmetic (the t of
 *   the next grid line recomputed from that line each step, never accumulated) and the same tie
 *   rule (through an exact grid corner the row steps first: "if tx < ty step column, else row");
 * - only cells inside the grid count, a cell is reported once, a hit wins over a miss, and
 *   cells with updatable[i] == 0 are reported as neither.
 *
 * Cells are flat indices row * width + col. Beams are walked outside the grid too (a beam may
 * start outside); a walk stops once it has left the grid moving away from it (rows and columns
 * only ever change in one direction per beam, so it cannot come back), and a beam whose
 * bounding box misses the grid is not walked at all.
 *
 * Deduplication without clearing: marks (one int32 per cell, kept by the caller from call to
 * call) holds stamp in every cell this call has reported (or passed over as not updatable); the
 * caller gives each call a stamp no cell holds yet (one more than the last, the marks zeroed
 * when the stamps run out: inverse_sensor_model.Scratch). Hit cells are marked first, so the
 * walks skip them: a hit wins over a miss.
 *
 * Pure C99, no dependencies; ctypes releases the GIL during the call.
 */
#include <math.h>
#include <stdint.h>

#define BIM_SCAN_OK 0
#define BIM_SCAN_BAD_ARGUMENT 1

/* Cell coordinates beyond this (2^52) would not convert to int64 exactly; no real scan has them. */
#define MAX_CELL_COORD 4503599627370496.0

static int coord_ok(double v)
{
    return fabs(v) < MAX_CELL_COORD; /* false for NaN and inf too */
}

/* Appends the cells of the segment (sx, sy) -> (x1, y1) that are inside the grid, updatable and
 * not yet marked in this call to out; returns the new count. */
static int64_t cross_beam(int64_t height, int64_t width, const uint8_t *updatable, int32_t *marks, int32_t stamp,
                          double sx, double sy, double x1, double y1, int64_t *out, int64_t n)
{
    const int64_t c0 = (int64_t)floor(sx), r0 = (int64_t)floor(sy);
    const int64_t c1 = (int64_t)floor(x1), r1 = (int64_t)floor(y1);
    /* every cell of the walk lies in the box spanned by its end cells */
    if ((c0 < 0 && c1 < 0) || (c0 >= width && c1 >= width) || (r0 < 0 && r1 < 0) || (r0 >= height && r1 >= height))
        return n;
    const double dx = x1 - sx, dy = y1 - sy;
    const int64_t step_c = dx > 0 ? 1 : -1, step_r = dy > 0 ? 1 : -1;
    int64_t cols_left = c1 > c0 ? c1 - c0 : c0 - c1, rows_left = r1 > r0 ? r1 - r0 : r0 - r1;
    int64_t c = c0, r = r0;
    /* t of the next column / row line crossed (inf once that axis is done): the line is c + 1
     * going right and c going left, exactly traverse_loop's c0 + kx / c0 + 1 - kx */
    double tx = cols_left ? ((double)(c + (step_c > 0)) - sx) / dx : INFINITY;
    double ty = rows_left ? ((double)(r + (step_r > 0)) - sy) / dy : INFINITY;
    for (;;) {
        if (c >= 0 && c < width && r >= 0 && r < height) {
            const int64_t cell = r * width + c;
            if (marks[cell] != stamp) {
                marks[cell] = stamp;
                if (!updatable || updatable[cell])
                    out[n++] = cell;
            }
        } else if ((step_c > 0 ? c >= width : c < 0) || (step_r > 0 ? r >= height : r < 0)) {
            return n; /* left the grid for good */
        }
        if (tx < ty) {
            c += step_c;
            tx = --cols_left ? ((double)(c + (step_c > 0)) - sx) / dx : INFINITY;
        } else if (rows_left) {
            r += step_r;
            ty = --rows_left ? ((double)(r + (step_r > 0)) - sy) / dy : INFINITY;
        } else {
            return n; /* both axes done (tx == ty == inf): the end cell was the last one */
        }
    }
}

/* One scan's hit and miss cells.
 *
 * height, width: the grid; updatable: height * width bytes, 0 where no beam may update the
 * cell, or NULL for all; (sx, sy): the start, in cells; per beam b < n_beams: the end of the
 * return (ex[b], ey[b]), the end of the cleared part (mx[b], my[b]), is_return[b] != 0 for a
 * return (only those hit). marks: height * width int32, and stamp (!= 0) a value none of them
 * holds (see the header comment). cells: room for height * width int64 (hits and misses are
 * disjoint sets of grid cells, so they always fit): receives *n_hits hit cells, then
 * *n_misses miss cells, each unique, in no particular order.
 *
 * Returns BIM_SCAN_BAD_ARGUMENT (writing nothing) for a non-positive grid, a stamp of 0 or a
 * coordinate that is not finite or beyond +-2^52 cells; else BIM_SCAN_OK. */
int bim_scan_cells(int64_t height, int64_t width, const uint8_t *updatable, double sx, double sy, int64_t n_beams,
                   const double *ex, const double *ey, const double *mx, const double *my, const uint8_t *is_return,
                   int32_t *marks, int32_t stamp, int64_t *cells, int64_t *n_hits, int64_t *n_misses)
{
    *n_hits = *n_misses = 0;
    if (height <= 0 || width <= 0 || n_beams < 0 || stamp == 0)
        return BIM_SCAN_BAD_ARGUMENT;
    if (!coord_ok(sx) || !coord_ok(sy))
        return BIM_SCAN_BAD_ARGUMENT;
    for (int64_t b = 0; b < n_beams; ++b)
        if (!coord_ok(ex[b]) || !coord_ok(ey[b]) || !coord_ok(mx[b]) || !coord_ok(my[b]))
            return BIM_SCAN_BAD_ARGUMENT;

    int64_t n = 0;
    /* hits first, so that the walks below skip them */
    for (int64_t b = 0; b < n_beams; ++b) {
        if (!is_return[b])
            continue;
        /* the last cell of traverse_loop(sx, sy, ex, ey) is the end point's cell */
        const int64_t c = (int64_t)floor(ex[b]), r = (int64_t)floor(ey[b]);
        if (c < 0 || c >= width || r < 0 || r >= height)
            continue;
        const int64_t cell = r * width + c;
        if (marks[cell] != stamp) {
            marks[cell] = stamp;
            if (!updatable || updatable[cell])
                cells[n++] = cell;
        }
    }
    *n_hits = n;
    for (int64_t b = 0; b < n_beams; ++b)
        n = cross_beam(height, width, updatable, marks, stamp, sx, sy, mx[b], my[b], cells, n);
    *n_misses = n - *n_hits;
    return BIM_SCAN_OK;
}
