/* Class-aware exact ray casting in C: the kernel behind semantic_amcl.map.NativeCaster.
 *
 * Same answers as the Python reference caster (raycast_reference.py, Amanatides & Woo with
 * supercover at exact corners): the distance along the ray at which it enters the first
 * blocking cell; 0 from inside a blocking cell; max_range when it leaves the grid, starts
 * outside it, or meets nothing within max_range.
 *
 * march_one() is raycast_march.py's algorithm one ray at a time, on its tables (see that
 * module: per padded cell and octant, the run of free cells along the major axis and a safe
 * jump distance): each step takes the further of "to the next blocking cell of this row or out
 * of the row" and the safe jump, so a typical beam takes a handful of steps. cast_one() is the
 * plain exact walk, used should march_one ever run out of steps (numerically stuck; never seen).
 *
 * Pure C99, no dependencies; ctypes releases the GIL during the call.
 */
#include <math.h>
#include <stdint.h>

/* The exact walk, cell by cell from the start (Amanatides & Woo, supercover at exact corners):
 * raycast_reference.py in C. Only for rays march_one() could not finish. */
static double cast_one(int32_t h, int32_t w, const uint8_t *blocking, double gx, double gy, double dx, double dy,
                       double reach)
{
    if (!isfinite(gx) || !isfinite(gy) || !isfinite(dx) || !isfinite(dy))
        return INFINITY;
    double fc = floor(gx), fr = floor(gy);
    if (fc < 0 || fc >= w || fr < 0 || fr >= h)
        return INFINITY;
    int32_t col = (int32_t)fc, row = (int32_t)fr;
    if (blocking[(int64_t)row * w + col])
        return 0.0;
    int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
    double ddx = dx != 0.0 ? 1.0 / fabs(dx) : INFINITY;
    double ddy = dy != 0.0 ? 1.0 / fabs(dy) : INFINITY;
    double tx = dx != 0.0 ? (dx > 0 ? col + 1 - gx : gx - col) * ddx : INFINITY;
    double ty = dy != 0.0 ? (dy > 0 ? row + 1 - gy : gy - row) * ddy : INFINITY;
    for (;;) {
        double t;
        if (tx < ty) {
            t = tx;
            col += sx;
            tx += ddx;
        } else if (ty < tx) {
            t = ty;
            row += sy;
            ty += ddy;
        } else { /* exactly through a corner: the two cells beside it count too */
            t = tx;
            if (t >= reach)
                return INFINITY;
            int32_t c1 = col + sx, r2 = row + sy;
            if (c1 >= 0 && c1 < w && blocking[(int64_t)row * w + c1])
                return t;
            if (r2 >= 0 && r2 < h && blocking[(int64_t)r2 * w + col])
                return t;
            col += sx;
            row += sy;
            tx += ddx;
            ty += ddy;
        }
        if (t >= reach || col < 0 || col >= w || row < 0 || row >= h)
            return INFINITY;
        if (blocking[(int64_t)row * w + col])
            return t;
    }
}

/* The kernel's table entries: raycast_march.py's float64 entries (run * 65536 + code) as one
 * uint32, |run| << 16 | code (build_tables(packed=True); the run's sign is the octant's
 * direction along a). Half the memory, and decoding is a shift and a mask instead of float
 * divisions. */
#define BLOCK 65535u
#define OUTSIDE 65534u
#define SAFE_SCALE 32.0
#define EPS 1e-6

#if defined(__GNUC__)
#define PREFETCH(p) __builtin_prefetch(p) /* read by this ray's next step, after the other lanes' */
#else
#define PREFETCH(p) ((void)0)
#endif

/* floor() as an integer without a libm call (no SSE4.1 assumed) */
static inline int64_t floor_i64(double x)
{
    int64_t r = (int64_t)x;
    return r - ((double)r > x);
}

/* One ray's state on the march tables (padded grid, units of cells). */
typedef struct {
    const uint32_t *oct; /* the table block of this ray's octant */
    int64_t stride, steps_left, ca, cb, dir; /* dir: +1 / -1 along a */
    double a0, b0, ua, ub, ia, ib, ba, bb, t;
} March;

/* Set up a ray from (gx, gy) (padded units). Returns a final range in cells (0, INFINITY) when
 * the start cell decides it, else -1 with *m ready to step. */
static double march_start(March *m, int32_t hp, int32_t wp, const uint32_t *table, double gx, double gy,
                          double ux, double uy, double reach)
{
    if (!isfinite(gx) || !isfinite(gy) || !isfinite(ux) || !isfinite(uy))
        return INFINITY;
    double cx = floor(gx), cy = floor(gy);
    if (!(cx >= 1 && cx < wp - 1 && cy >= 1 && cy < hp - 1))
        return INFINITY;
    uint32_t code0 = table[(int64_t)cy * wp + (int64_t)cx] & 0xffffu;
    if (code0 == BLOCK)
        return 0.0;
    if (code0 >= OUTSIDE)
        return INFINITY;
    int xmaj = fabs(ux) >= fabs(uy);
    m->a0 = xmaj ? gx : gy;
    m->b0 = xmaj ? gy : gx;
    m->ua = xmaj ? ux : uy;
    m->ub = xmaj ? uy : ux;
    m->ia = 1.0 / m->ua;
    m->ib = m->ub != 0.0 ? 1.0 / m->ub : 1e30;
    int fwd = m->ua > 0;
    m->dir = fwd ? 1 : -1;
    m->ba = (fwd ? 1.0 + EPS : -EPS) - m->a0;
    m->bb = (m->ub > 0 ? 1.0 + EPS : (m->ub < 0 ? -EPS : 1.0)) - m->b0;
    int64_t block = (int64_t)hp * wp;
    m->stride = xmaj ? wp : hp;
    m->oct = table + (xmaj ? 0 : 4 * block) + (fwd ? 0 : 2 * block) + (m->ub < 0 ? block : 0);
    m->ca = (int64_t)(xmaj ? cx : cy);
    m->cb = (int64_t)(xmaj ? cy : cx);
    m->t = 0.0;
    PREFETCH(m->oct + m->cb * m->stride + m->ca);
    m->steps_left = 2 * (int64_t)reach + 16; /* at worst one cell per step */
    return -1.0;
}

/* One step: returns the range in cells (INFINITY for none), NAN when out of steps, or -1 to go on. */
static double march_step(March *m, double reach)
{
    uint32_t e = m->oct[m->cb * m->stride + m->ca];
    uint32_t v = e & 0xffffu;
    if (m->t >= reach)
        return INFINITY;
    if (v >= OUTSIDE) {
        if (v != BLOCK)
            return INFINITY;
        /* exact entry into the hit cell: the later of its two slab entries */
        double ea = ((double)(m->ca + (m->ua < 0)) - m->a0) * m->ia;
        double eb = m->ub != 0.0 ? ((double)(m->cb + (m->ub < 0)) - m->b0) * m->ib : -INFINITY;
        double hit = ea > eb ? ea : eb;
        hit = hit > 0.0 ? hit : 0.0;
        return hit < reach ? hit : INFINITY;
    }
    if (m->steps_left-- <= 0)
        return NAN;
    double to_block = ((double)(m->ca + m->dir * (int64_t)(e >> 16)) + m->ba) * m->ia;
    double out_of_row = ((double)m->cb + m->bb) * m->ib;
    double step = to_block < out_of_row ? to_block : out_of_row;
    double jump = m->t + (double)v * (1.0 / SAFE_SCALE);
    m->t = jump > step ? jump : step;
    m->ca = floor_i64(m->a0 + m->t * m->ua);
    m->cb = floor_i64(m->b0 + m->t * m->ub);
    PREFETCH(m->oct + m->cb * m->stride + m->ca);
    return -1.0;
}

/* a range in cells (INFINITY: none) as metres, never beyond max_range */
static inline double to_metres(double r, double res, double reach, double max_range)
{
    double m = r * res;
    return r < reach && m < max_range ? m : max_range;
}

/* Ranges (m) of n rays from world points (x[i], y[i]) along the unit directions (ux[i], uy[i])
 * (cos and sin of the beam angle: numpy computes them several times faster than libm) into out[i].
 * table: raycast_march.py's (8, hp * wp) tables of the padded grid (hp = h + 2, wp = w + 2), packed;
 * blocking: the unpadded h x w mask (1 = blocking) for the fallback. Origin (ox, oy) m, res m per
 * cell. Returns the number of rays that needed the fallback. */
int64_t sa_cast(int32_t h, int32_t w, const uint32_t *table, const uint8_t *blocking, double ox, double oy,
                double res, int64_t n, const double *x, const double *y, const double *ux, const double *uy,
                double max_range, double *out)
{
    /* Rays advance in lock step, LANES at a time: each step's table read depends on the last
     * one, so one ray alone waits on every cache miss; independent rays overlap them. */
    enum { LANES = 32 };
    March lane[LANES];
    int64_t ray[LANES];
    int active = 0;
    int64_t next = 0, fallbacks = 0;
    double reach = max_range / res;
    for (;;) {
        while (active < LANES && next < n) { /* refill the lanes */
            int64_t i = next++;
            double r = march_start(&lane[active], h + 2, w + 2, table, (x[i] - ox) / res + 1.0,
                                   (y[i] - oy) / res + 1.0, ux[i], uy[i], reach);
            if (r >= 0.0)
                out[i] = to_metres(r, res, reach, max_range);
            else
                ray[active++] = i;
        }
        if (active == 0)
            return fallbacks;
        for (int j = 0; j < active;) {
            double r = march_step(&lane[j], reach);
            if (r == -1.0) {
                j++;
                continue;
            }
            int64_t i = ray[j];
            if (isnan(r)) { /* numerically stuck (never seen): the simple exact walk */
                r = cast_one(h, w, blocking, (x[i] - ox) / res, (y[i] - oy) / res, ux[i], uy[i], reach);
                fallbacks++;
            }
            out[i] = to_metres(r, res, reach, max_range);
            lane[j] = lane[--active]; /* retire: the last lane takes its place */
            ray[j] = ray[active];
        }
    }
}

/* ---- The tables, built in C: raycast_march.build_tables(blocking, packed=True), entry for entry.
 *
 * The numpy build takes ~0.5 s on an office floor, all of it between a new map arriving and the
 * first pose; this one takes a few tens of ms, so the tables need no disk cache. The float
 * steps are numpy's, in numpy's order, so both builds give the same bits (the tests compare
 * them entry by entry). */
#define SAFE_CAP 65000.0
#ifndef M_PI /* not in strict C99's math.h */
#define M_PI 3.14159265358979323846
#endif

/* Squared distance from every cell to the nearest zero cell, as exact integers (scipy's
 * distance_transform_edt before its sqrt): the nearest zero of each column (two sweeps over the
 * rows), then per row the lower envelope of parabolas (Felzenszwalb & Huttenlocher). Every
 * column must hold a zero: the padded grid's border ring does. f, v: w entries, z: w + 1. */
static void squared_edt(int32_t h, int32_t w, const uint8_t *zero, double *d2, double *f, int32_t *v, double *z)
{
    for (int32_t c = 0; c < w; c++)
        f[c] = INFINITY; /* cells since the last zero above */
    for (int32_t r = 0; r < h; r++)
        for (int32_t c = 0; c < w; c++) {
            f[c] = zero[(int64_t)r * w + c] ? 0.0 : f[c] + 1.0;
            d2[(int64_t)r * w + c] = f[c];
        }
    for (int32_t c = 0; c < w; c++)
        f[c] = INFINITY; /* below */
    for (int32_t r = h - 1; r >= 0; r--)
        for (int32_t c = 0; c < w; c++) {
            f[c] = zero[(int64_t)r * w + c] ? 0.0 : f[c] + 1.0;
            double *d = &d2[(int64_t)r * w + c];
            double near = f[c] < *d ? f[c] : *d;
            *d = near * near;
        }
    for (int32_t r = 0; r < h; r++) {
        double *row = d2 + (int64_t)r * w;
        for (int32_t c = 0; c < w; c++)
            f[c] = row[c];
        int32_t k = 0;
        v[0] = 0;
        z[0] = -INFINITY;
        z[1] = INFINITY;
        for (int32_t q = 1; q < w; q++) {
            double s;
            for (;;) { /* z[0] = -inf ends this at k = 0 at the latest: every f is finite */
                int32_t p = v[k];
                s = ((f[q] + (double)q * q) - (f[p] + (double)p * p)) / (2.0 * (double)(q - p));
                if (s > z[k])
                    break;
                k--;
            }
            k++;
            v[k] = q;
            z[k] = s;
            z[k + 1] = INFINITY;
        }
        k = 0;
        for (int32_t c = 0; c < w; c++) {
            while (z[k + 1] < c)
                k++;
            double dc = (double)(c - v[k]);
            row[c] = dc * dc + f[v[k]];
        }
    }
}

/* One octant block (see build_tables) of a frame: nb x na row-major obst and iso (frame 1 is
 * the transposed grid) and out. sa / sb reverse a / b as numpy's [::-1] views do; i, j are
 * the reversed coordinates, in which _octant_safe's chamfer distance P(i, j) depends on
 * P(i, j + 1) and P(i + 1, j + 1): rows are done from the last, each from its last column.
 * p_below, p_row: na scratch entries each. */
static void octant_block(int32_t nb, int32_t na, const uint8_t *obst, const double *iso, int sa, int sb,
                         double *p_below, double *p_row, uint32_t *out)
{
    const double sqrt2 = sqrt(2.0), cos8 = cos(M_PI / 8.0);
    for (int32_t j = 0; j < na; j++)
        p_below[j] = 0.0; /* beyond the last row (and column): outside, an obstacle */
    for (int32_t i = nb - 1; i >= 0; i--) {
        int32_t b = sb ? nb - 1 - i : i;
        const uint8_t *o = obst + (int64_t)b * na;
        const double *d = iso + (int64_t)b * na;
        uint32_t *e = out + (int64_t)b * na;
#define FRAME_A(j) (sa ? na - 1 - (j) : (j))
        double next = 0.0; /* P(i, j + 1) */
        for (int32_t j = na - 1; j >= 0; j--) {
            double straight = next + 1.0, diag = (j + 1 < na ? p_below[j + 1] : 0.0) + sqrt2;
            next = o[FRAME_A(j)] ? 0.0 : (straight < diag ? straight : diag);
            p_row[j] = next;
        }
        int64_t run = 0; /* free cells after j along +j (_runs_forward) */
        for (int32_t j = na - 1; j >= 0; j--) {
            int32_t a = FRAME_A(j);
            uint32_t code;
            if (o[a]) {
                code = b == 0 || b == nb - 1 || a == 0 || a == na - 1 ? OUTSIDE : BLOCK;
            } else {
                double behind = j >= 1 ? p_row[j - 1] : 0.0; /* P of the cell behind */
                double octant = behind * cos8 - 1.0 - sqrt2;
                octant = octant > 0.0 ? octant : 0.0;
                double safe = (double)floor_i64((d[a] > octant ? d[a] : octant) * SAFE_SCALE);
                code = (uint32_t)(safe < SAFE_CAP ? safe : SAFE_CAP);
            }
            e[a] = (uint32_t)(run < 65535 ? run : 65535) << 16 | code;
            run = o[a] ? 0 : run + 1;
        }
#undef FRAME_A
        double *t = p_below;
        p_below = p_row;
        p_row = t;
    }
}

/* The scratch sa_build_tables needs, in doubles. */
int64_t sa_table_scratch(int32_t h, int32_t w)
{
    int64_t cells = (int64_t)(h + 2) * (w + 2), side = (h > w ? h : w) + 3;
    return 3 * cells + 5 * side;
}

/* build_tables(blocking, packed=True) into table (8 x (h + 2) * (w + 2) uint32). scratch:
 * sa_table_scratch(h, w) doubles from the caller (numpy), so this allocates nothing and cannot fail. */
/* Tables are kept on disk (raycast_native.cached_native_tables): bump TABLES_FORMAT there when
   what this writes changes. */
void sa_build_tables(int32_t h, int32_t w, const uint8_t *blocking, uint32_t *table, double *scratch)
{
    int32_t hp = h + 2, wp = w + 2, side = (hp > wp ? hp : wp) + 1;
    int64_t cells = (int64_t)hp * wp;
    double *iso = scratch, *iso_t = scratch + cells; /* squared first, then the distance; transposed */
    uint8_t *obst = (uint8_t *)(scratch + 2 * cells); /* 3 x cells bytes: obst, its transpose, dilated */
    uint8_t *obst_t = obst + cells, *dilated = obst_t + cells;
    double *f = scratch + 3 * cells, *z = f + side, *p_below = z + side, *p_row = p_below + side;
    int32_t *v = (int32_t *)(p_row + side);
    for (int32_t r = 0; r < hp; r++)
        for (int32_t c = 0; c < wp; c++)
            obst[(int64_t)r * wp + c] = r == 0 || c == 0 || r == hp - 1 || c == wp - 1 ||
                                        blocking[(int64_t)(r - 1) * w + (c - 1)];
    /* _safe_distance: distance to the obstacles dilated by one cell (3 x 3) */
    for (int32_t r = 0; r < hp; r++)
        for (int32_t c = 0; c < wp; c++) {
            uint8_t any = 0;
            for (int32_t rr = r > 0 ? r - 1 : 0; rr <= r + 1 && rr < hp && !any; rr++)
                for (int32_t cc = c > 0 ? c - 1 : 0; cc <= c + 1 && cc < wp && !any; cc++)
                    any = obst[(int64_t)rr * wp + cc];
            dilated[(int64_t)r * wp + c] = any;
        }
    squared_edt(hp, wp, dilated, iso, f, v, z);
    for (int64_t k = 0; k < cells; k++)
        iso[k] = sqrt(iso[k]);
    for (int32_t r = 0; r < hp; r++)
        for (int32_t c = 0; c < wp; c++) {
            iso_t[(int64_t)c * hp + r] = iso[(int64_t)r * wp + c];
            obst_t[(int64_t)c * hp + r] = obst[(int64_t)r * wp + c];
        }
    for (int frame = 0; frame < 2; frame++)
        for (int sa = 0; sa < 2; sa++)
            for (int sb = 0; sb < 2; sb++)
                octant_block(frame ? wp : hp, frame ? hp : wp, frame ? obst_t : obst, frame ? iso_t : iso, sa, sb,
                             p_below, p_row, table + (4 * frame + 2 * sa + sb) * cells);
}
