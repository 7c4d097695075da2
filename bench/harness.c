/* Native timing of generated functions: no Python, no conversions.
 *
 *   harness [--fixed NAME FILE]... [--against LIB2 PREFIX2] LIB PREFIX REPEATS FUNCTION...
 *
 * Loads LIB (a build's lib<robot>.so, or a group's lib<robot>_<group>.so) with dlopen, and for
 * each FUNCTION (e.g. M) finds the CasADi entry point <PREFIX>_<FUNCTION> and its sparsity/work
 * queries (PREFIX: <robot> for the core library, <robot>_<group> for a group's). Inputs are 64
 * random states in [-1, 1], except an input named NAME (CasADi's <PREFIX>_<FUNCTION>_name_in)
 * of a --fixed option: it holds the whitespace-separated numbers of FILE in every state (e.g. the
 * robot's parameters pi, so that forward dynamics factors a positive definite mass matrix).
 * Each sample times PASSES passes over the states by the thread's CPU time
 * (clock_gettime(CLOCK_THREAD_CPUTIME_ID): other load on the machine does not inflate it), less
 * the cost of reading the clock, and divides by the number of calls. Prints one line per
 * function: "name median_ns min_ns" over REPEATS samples. With --against, the same functions of
 * LIB2 (entry points <PREFIX2>_<FUNCTION>, the same input states) are timed too, sample by sample
 * in alternation with LIB's (taking turns going first), so that both sides see the same spells
 * of a shared machine; their lines follow, as "against:name median_ns min_ns". The random
 * states depend on the function's name only, so both libraries get the same ones where their
 * inputs have the same sizes (not for a peer whose q holds cos/sin pairs of unbounded joints). Compiled and run by bench/run.py and
 * bench/groups.py.
 */
#define _POSIX_C_SOURCE 199309L
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef long long int casadi_int;
typedef int (*eval_fn)(const double**, double**, casadi_int*, double*, int);
typedef casadi_int (*count_fn)(void);
typedef const casadi_int* (*sparsity_fn)(casadi_int);
typedef int (*work_fn)(casadi_int*, casadi_int*, casadi_int*, casadi_int*);
typedef const char* (*name_fn)(casadi_int);

#define STATES 64
#define PASSES 4
#define MAX_FIXED 8

/* An input held at given values: its name and the numbers read from its file. */
typedef struct {
    const char* name;
    double* values;
    casadi_int count;
} fixed_input;

/* The numbers of PATH (whitespace separated); exits with a message when it cannot be read. */
static fixed_input read_fixed(const char* name, const char* path) {
    fixed_input f = {name, NULL, 0};
    size_t capacity = 64;
    double x;
    FILE* in = fopen(path, "r");
    if (in == NULL) {
        fprintf(stderr, "harness: cannot open %s (values of input %s)\n", path, name);
        exit(2);
    }
    f.values = malloc(sizeof(double) * capacity);
    while (fscanf(in, "%lf", &x) == 1) {
        if ((size_t)f.count == capacity) f.values = realloc(f.values, sizeof(double) * (capacity *= 2));
        f.values[f.count++] = x;
    }
    if (!feof(in)) {
        fprintf(stderr, "harness: %s: not a number after %lld values\n", path, f.count);
        exit(2);
    }
    fclose(in);
    return f;
}

static double now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int compare(const void* a, const void* b) {
    double x = *(const double*)a, y = *(const double*)b;
    return (x > y) - (x < y);
}

/* Median cost of one pair of clock readings [ns]. */
static double clock_overhead(void) {
    double samples[101];
    int i;
    for (i = 0; i < 101; ++i) {
        double t0 = now_ns();
        samples[i] = now_ns() - t0;
    }
    qsort(samples, 101, sizeof(double), compare);
    return samples[50];
}

static void* symbol(void* lib, const char* prefix, const char* name, const char* suffix) {
    char buf[256];
    void* p;
    snprintf(buf, sizeof(buf), "%s_%s%s", prefix, name, suffix);
    p = dlsym(lib, buf);
    if (p == NULL) {
        fprintf(stderr, "harness: symbol %s not found in the library\n", buf);
        exit(2);
    }
    return p;
}

/* CasADi's compressed sparsity: {nrow, ncol, 1} when dense, else {nrow, ncol, colind..., row...}
 * with colind[0] == 0 and colind[ncol] the number of nonzeros. */
static casadi_int nnz(const casadi_int* sp) { return sp[2] == 1 ? sp[0] * sp[1] : sp[2 + sp[1]]; }

/* One function of one library, ready to be timed: its entry point, work arrays and states. */
typedef struct {
    eval_fn f;
    casadi_int n_in;
    const double** arg;
    double** res;
    double** inputs;
    casadi_int in_nnz[16];
    casadi_int* iw;
    double* w;
    double* samples;
} timed_function;

/* Sets up <prefix>_<name> of lib with STATES random states (the same for the same seed), each
 * input named by a --fixed option held at its values. */
static timed_function prepare(void* lib, const char* prefix, const char* name, int repeats,
                              const fixed_input* fixed, int n_fixed, unsigned seed) {
    timed_function t;
    eval_fn f = (eval_fn)symbol(lib, prefix, name, "");   /* first: an unknown name is named */
    casadi_int n_out = ((count_fn)symbol(lib, prefix, name, "_n_out"))();
    sparsity_fn sp_in = (sparsity_fn)symbol(lib, prefix, name, "_sparsity_in");
    sparsity_fn sp_out = (sparsity_fn)symbol(lib, prefix, name, "_sparsity_out");
    casadi_int sz_arg, sz_res, sz_iw, sz_w, i, k;
    t.f = f;
    t.n_in = ((count_fn)symbol(lib, prefix, name, "_n_in"))();
    ((work_fn)symbol(lib, prefix, name, "_work"))(&sz_arg, &sz_res, &sz_iw, &sz_w);
    t.arg = calloc((size_t)(sz_arg + 1), sizeof(double*));
    t.res = calloc((size_t)(sz_res + 1), sizeof(double*));
    t.inputs = calloc((size_t)(t.n_in + 1), sizeof(double*));
    t.iw = calloc((size_t)(sz_iw + 1), sizeof(casadi_int));
    t.w = calloc((size_t)(sz_w + 1), sizeof(double));
    t.samples = malloc(sizeof(double) * (size_t)repeats);
    if (t.n_in > 16) {
        fprintf(stderr, "harness: %s_%s has more than 16 inputs\n", prefix, name);
        exit(2);
    }
    srand(seed);
    for (i = 0; i < t.n_in; ++i) {
        casadi_int m = t.in_nnz[i] = nnz(sp_in(i));
        const fixed_input* held = NULL;
        int j;
        if (n_fixed > 0) {
            const char* in_name = ((name_fn)symbol(lib, prefix, name, "_name_in"))(i);
            for (j = 0; j < n_fixed; ++j)
                if (strcmp(in_name, fixed[j].name) == 0) held = &fixed[j];
        }
        if (held != NULL && held->count != m) {
            fprintf(stderr, "harness: input %s of %s has %lld values, its file %lld\n",
                    held->name, name, m, held->count);
            exit(2);
        }
        t.inputs[i] = malloc(sizeof(double) * (size_t)(m * STATES));
        for (k = 0; k < m * STATES; ++k)
            t.inputs[i][k] = held != NULL ? held->values[k % m] : 2.0 * rand() / RAND_MAX - 1.0;
    }
    for (i = 0; i < n_out; ++i) t.res[i] = calloc((size_t)nnz(sp_out(i)), sizeof(double));
    return t;
}

/* Nanoseconds per call of one sample: PASSES passes over the states. */
static double sample(timed_function* t, double overhead, volatile double* sink) {
    double t0 = now_ns(), t1;
    casadi_int i, k;
    int p;
    for (p = 0; p < PASSES; ++p) {
        for (k = 0; k < STATES; ++k) {
            for (i = 0; i < t->n_in; ++i) t->arg[i] = t->inputs[i] + k * t->in_nnz[i];
            t->f(t->arg, t->res, t->iw, t->w, 0);
            *sink += t->res[0][0];
        }
    }
    t1 = now_ns();
    return (t1 - t0 - overhead) / (STATES * PASSES);
}

static void* open_library(const char* path) {
    void* lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "harness: %s\n", dlerror());
        exit(2);
    }
    return lib;
}

int main(int argc, char** argv) {
    void* libs[2] = {NULL, NULL};
    const char* prefixes[2] = {NULL, NULL};
    const char* labels[2] = {"", "against:"};
    int repeats, a, first = 1, n_fixed = 0, n_libs = 1, l;
    double overhead;
    volatile double sink = 0.0;
    fixed_input fixed[MAX_FIXED];
    for (;;) {
        if (first + 2 < argc && strcmp(argv[first], "--fixed") == 0 && n_fixed < MAX_FIXED) {
            fixed[n_fixed++] = read_fixed(argv[first + 1], argv[first + 2]);
        } else if (first + 2 < argc && strcmp(argv[first], "--against") == 0 && n_libs == 1) {
            libs[1] = open_library(argv[first + 1]);
            prefixes[1] = argv[first + 2];
            n_libs = 2;
        } else {
            break;
        }
        first += 3;
    }
    argc -= first - 1;
    argv += first - 1;
    if (argc < 5 || strncmp(argv[1], "--", 2) == 0) {
        fprintf(stderr, "usage: harness [--fixed NAME FILE]... [--against LIB2 PREFIX2] LIB PREFIX "
                        "REPEATS FUNCTION... (at most %d --fixed)\n", MAX_FIXED);
        return 2;
    }
    libs[0] = open_library(argv[1]);
    prefixes[0] = argv[2];
    repeats = atoi(argv[3]);
    if (repeats < 1) {
        fprintf(stderr, "harness: REPEATS must be a positive integer, got %s\n", argv[3]);
        return 2;
    }
    overhead = clock_overhead();
    for (a = 4; a < argc; ++a) {
        timed_function t[2];
        int s, j;
        unsigned seed = 5381u;             /* the states depend on the function's name only */
        const char* c;
        for (c = argv[a]; *c; ++c) seed = seed * 33u + (unsigned char)*c;
        for (l = 0; l < n_libs; ++l)
            t[l] = prepare(libs[l], prefixes[l], argv[a], repeats, fixed, n_fixed, seed);
        for (s = -repeats / 10 - 1; s < repeats; ++s) { /* the first passes warm up */
            for (j = 0; j < n_libs; ++j) {   /* the two libraries take turns going first */
                double x;
                l = (j + (s & 1)) % n_libs;
                x = sample(&t[l], overhead, &sink);
                if (s >= 0) t[l].samples[s] = x;
            }
        }
        for (l = 0; l < n_libs; ++l) {
            qsort(t[l].samples, (size_t)repeats, sizeof(double), compare);
            printf("%s%s %.1f %.1f\n", labels[l], argv[a], t[l].samples[repeats / 2], t[l].samples[0]);
        }
        fflush(stdout);
    }
    return sink == 12345.678 ? 1 : 0;
}
