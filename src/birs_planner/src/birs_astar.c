/* A* on an 8-connected grid of cost factors: the search kernel behind birs_planner.navigation.astar.
 *
 * Pure C99, no dependencies, loaded by ctypes (which releases the GIL during the call, so
 * concurrent plans run in parallel). Every call allocates its own working memory.
 *
 * Graph (identical to AStar.edges() in astar.py): cell u = row * width + col is traversable
 * when factor[u] is finite (>= 1); a step to any of the 8 neighbours v costs
 * length(u,v) * (factor[u] + factor[v]) / 2, length 1 or sqrt(2) cells; a diagonal step may
 * not cut a corner, i.e. both orthogonal neighbours it passes must be traversable.
 *
 * Heuristic: octile distance (admissible and consistent since every factor is >= 1), raised
 * by the ALT landmark bound max_L |d(L,v) - d(L,goal)| when landmark distances are given
 * (valid because the graph is symmetric; the distances come as float, so the bound gives up
 * their rounding, 1e-6 relative, to stay admissible). Ties on f prefer the deeper node (larger g), which
 * keeps open-floor searches from flooding equal-f plateaus. A closed node is re-opened if a
 * cheaper way to it appears, so rounding in landmark distances cannot cost optimality.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#define SQRT2 1.41421356237309504880
#define BIRS_OK 0
#define BIRS_UNREACHABLE 1
#define BIRS_BAD_ARGUMENT 2
#define BIRS_NO_MEMORY 3
#define BIRS_PATH_BUFFER_TOO_SMALL 4

enum { UNSEEN = 0, OPEN = 1, CLOSED = 2 };

typedef struct {
    int32_t *node; /* heap slot -> node */
    double *f;     /* heap slot -> f of that node */
    double *g;     /* heap slot -> g of that node (tie-break) */
    int32_t *pos;  /* node -> heap slot (valid while OPEN) */
    int64_t size;
} Heap;

static int before(const Heap *h, int64_t a, int64_t b)
{
    return h->f[a] < h->f[b] || (h->f[a] == h->f[b] && h->g[a] > h->g[b]);
}

static void heap_swap(Heap *h, int64_t a, int64_t b)
{
    int32_t na = h->node[a], nb = h->node[b];
    double fa = h->f[a], ga = h->g[a];
    h->node[a] = nb; h->f[a] = h->f[b]; h->g[a] = h->g[b];
    h->node[b] = na; h->f[b] = fa; h->g[b] = ga;
    h->pos[nb] = (int32_t)a;
    h->pos[na] = (int32_t)b;
}

static void sift_up(Heap *h, int64_t i)
{
    while (i > 0) {
        int64_t parent = (i - 1) / 2;
        if (!before(h, i, parent))
            break;
        heap_swap(h, i, parent);
        i = parent;
    }
}

static void sift_down(Heap *h, int64_t i)
{
    for (;;) {
        int64_t l = 2 * i + 1, r = l + 1, best = i;
        if (l < h->size && before(h, l, best))
            best = l;
        if (r < h->size && before(h, r, best))
            best = r;
        if (best == i)
            return;
        heap_swap(h, i, best);
        i = best;
    }
}

static void heap_push(Heap *h, int32_t node, double f, double g)
{
    int64_t i = h->size++;
    h->node[i] = node; h->f[i] = f; h->g[i] = g;
    h->pos[node] = (int32_t)i;
    sift_up(h, i);
}

static void heap_decrease(Heap *h, int32_t node, double f, double g)
{
    int64_t i = h->pos[node];
    h->f[i] = f; h->g[i] = g;
    sift_up(h, i);
}

static int32_t heap_pop(Heap *h)
{
    int32_t top = h->node[0];
    h->size--;
    if (h->size > 0) {
        h->node[0] = h->node[h->size]; h->f[0] = h->f[h->size]; h->g[0] = h->g[h->size];
        h->pos[h->node[0]] = 0;
        sift_down(h, 0);
    }
    return top;
}

static double heuristic(int32_t v, int32_t vr, int32_t vc, int32_t goal, int32_t goal_r, int32_t goal_c,
                        const float *landmarks, int32_t n_landmarks, int64_t n)
{
    if (goal < 0)
        return 0.0;
    int32_t dx = abs(vc - goal_c), dy = abs(vr - goal_r);
    int32_t lo = dx < dy ? dx : dy, hi = dx < dy ? dy : dx;
    double h = hi + (SQRT2 - 1.0) * lo;
    for (int32_t k = 0; k < n_landmarks; k++) {
        double dv = landmarks[k * n + v], dg = landmarks[k * n + goal];
        double b = fabs(dv - dg) - 1e-6 * (dv + dg);
        if (b > h) /* false for NaN (a cell the landmark does not reach) */
            h = b;
    }
    return h;
}

/* Lowest-cost path from start to goal (cell indices), or with goal < 0 a full Dijkstra from
 * start whose costs-to-come go to g_out (INFINITY where unreached; used for landmarks).
 *
 * path_out/path_len: buffer for the path, start first; *path_len holds its capacity on entry
 * and the number of cells on return. cost_out: path cost in cells x factor. expanded_out:
 * nodes closed. Returns one of the BIRS_* codes above. */
int birs_astar(int32_t height, int32_t width, const float *factor, int32_t start, int32_t goal,
               const float *landmarks, int32_t n_landmarks, double *g_out,
               int32_t *path_out, int64_t *path_len, double *cost_out, int64_t *expanded_out)
{
    static const int dr[8] = {0, 0, 1, -1, 1, 1, -1, -1};
    static const int dc[8] = {1, -1, 0, 0, 1, -1, 1, -1};
    static const double len[8] = {1, 1, 1, 1, SQRT2, SQRT2, SQRT2, SQRT2};
    int64_t n = (int64_t)height * width;
    if (height <= 0 || width <= 0 || n > INT32_MAX || start < 0 || start >= n || goal >= n
        || !isfinite(factor[start]) || (goal >= 0 && !isfinite(factor[goal])))
        return BIRS_BAD_ARGUMENT;

    double *g = g_out ? g_out : malloc(n * sizeof(double));
    int32_t *parent = malloc(n * sizeof(int32_t));
    unsigned char *state = calloc(n, 1);
    Heap heap = {malloc(n * sizeof(int32_t)), malloc(n * sizeof(double)), malloc(n * sizeof(double)),
                 malloc(n * sizeof(int32_t)), 0};
    int rc = BIRS_UNREACHABLE;
    int64_t expanded = 0;
    int32_t goal_r = goal >= 0 ? goal / width : 0, goal_c = goal >= 0 ? goal % width : 0;
    if (!g || !parent || !state || !heap.node || !heap.f || !heap.g || !heap.pos) {
        rc = BIRS_NO_MEMORY;
        goto done;
    }
    if (g_out)
        for (int64_t i = 0; i < n; i++)
            g_out[i] = INFINITY;

    g[start] = 0.0;
    parent[start] = -1;
    state[start] = OPEN;
    heap_push(&heap, start, heuristic(start, start / width, start % width, goal, goal_r, goal_c, landmarks,
                                      n_landmarks, n), 0.0);
    while (heap.size > 0) {
        int32_t u = heap_pop(&heap);
        state[u] = CLOSED;
        expanded++;
        if (u == goal) {
            rc = BIRS_OK;
            break;
        }
        int32_t ur = u / width, uc = u % width;
        double gu = g[u], fu = factor[u];
        for (int k = 0; k < 8; k++) {
            int32_t vr = ur + dr[k], vc = uc + dc[k];
            if (vr < 0 || vr >= height || vc < 0 || vc >= width)
                continue;
            int32_t v = vr * width + vc;
            double fv = factor[v];
            if (!isfinite(fv))
                continue;
            if (k >= 4 && (!isfinite(factor[vr * width + uc]) || !isfinite(factor[ur * width + vc])))
                continue; /* no cutting a lethal corner */
            double gv = gu + len[k] * 0.5 * (fu + fv);
            if (state[v] != UNSEEN && gv >= g[v])
                continue;
            g[v] = gv;
            parent[v] = u;
            double f = gv + heuristic(v, vr, vc, goal, goal_r, goal_c, landmarks, n_landmarks, n);
            if (state[v] == OPEN) {
                heap_decrease(&heap, v, f, gv);
            } else {
                state[v] = OPEN;
                heap_push(&heap, v, f, gv);
            }
        }
    }
    if (goal < 0) {
        rc = BIRS_OK;
        /* g_out entries of unseen cells were set to INFINITY above and never written */
    } else if (rc == BIRS_OK) {
        int64_t count = 0;
        for (int32_t v = goal; v >= 0; v = parent[v])
            count++;
        if (count > *path_len) {
            rc = BIRS_PATH_BUFFER_TOO_SMALL;
        } else {
            int64_t i = count;
            for (int32_t v = goal; v >= 0; v = parent[v])
                path_out[--i] = v;
            *path_len = count;
            *cost_out = g[goal];
        }
    }
done:
    *expanded_out = expanded;
    if (!g_out)
        free(g);
    free(parent);
    free(state);
    free(heap.node);
    free(heap.f);
    free(heap.g);
    free(heap.pos);
    return rc;
}

/* Exact Euclidean distance transform clipped at ``bound`` (Felzenszwalb & Huttenlocher, "Distance
 * Transforms of Sampled Functions", 2012): out[r * width + c] = min(bound, distance in cells from
 * (r, c) to the centre of the nearest cell with blocked != 0; bound when there is none).
 *
 * Pass 1 (row by row, cache-friendly): the distance along the column to the nearest blocked cell,
 * above then below, kept squared in ``out``; one farther than ``bound`` can only give a 2-D
 * distance farther than it, so it is dropped. Pass 2 (each row): the lower envelope of the
 * parabolas (x - q)^2 + f(q) over the remaining q. Working memory is a few rows, not the map. */
int birs_distance_transform(int32_t height, int32_t width, const unsigned char *blocked, double bound, float *out)
{
    if (height <= 0 || width <= 0 || !(bound >= 0))
        return BIRS_BAD_ARGUMENT;
    const double far = INFINITY;
    int32_t *run = malloc(width * sizeof(int32_t)), *v = malloc(width * sizeof(int32_t));
    double *f = malloc(width * sizeof(double)), *z = malloc((width + 1) * sizeof(double));
    if (!run || !v || !f || !z) {
        free(run); free(v); free(f); free(z);
        return BIRS_NO_MEMORY;
    }
    const int32_t cap = (int32_t)ceil(bound) + 1; /* column runs are counted up to this */
    for (int32_t c = 0; c < width; c++)
        run[c] = cap;
    for (int32_t r = 0; r < height; r++) { /* nearest blocked cell at or above, in the column */
        const unsigned char *b = blocked + (int64_t)r * width;
        float *o = out + (int64_t)r * width;
        for (int32_t c = 0; c < width; c++) {
            run[c] = b[c] ? 0 : (run[c] < cap ? run[c] + 1 : cap);
            o[c] = (float)run[c];
        }
    }
    for (int32_t c = 0; c < width; c++)
        run[c] = cap;
    for (int32_t r = height - 1; r >= 0; r--) { /* ... or below; squared, or far */
        const unsigned char *b = blocked + (int64_t)r * width;
        float *o = out + (int64_t)r * width;
        for (int32_t c = 0; c < width; c++) {
            run[c] = b[c] ? 0 : (run[c] < cap ? run[c] + 1 : cap);
            double d = o[c] < run[c] ? o[c] : run[c];
            o[c] = d > bound ? (float)far : (float)(d * d);
        }
    }
    for (int32_t r = 0; r < height; r++) {
        float *o = out + (int64_t)r * width;
        int32_t k = -1;
        for (int32_t q = 0; q < width; q++) {
            f[q] = o[q];
            if (!isfinite(f[q]))
                continue;
            double s = -INFINITY;
            while (k >= 0) {
                int32_t p = v[k];
                s = ((f[q] + (double)q * q) - (f[p] + (double)p * p)) / (2.0 * (q - p));
                if (s > z[k])
                    break;
                k--;
            }
            k++;
            v[k] = q;
            z[k] = k == 0 ? -INFINITY : s;
            z[k + 1] = INFINITY;
        }
        if (k < 0) {
            for (int32_t q = 0; q < width; q++)
                o[q] = (float)bound;
            continue;
        }
        int32_t j = 0;
        for (int32_t q = 0; q < width; q++) {
            while (z[j + 1] < q)
                j++;
            double dq = q - v[j];
            double d = sqrt(dq * dq + f[v[j]]);
            o[q] = (float)(d < bound ? d : bound);
        }
    }
    free(run); free(v); free(f); free(z);
    return BIRS_OK;
}
