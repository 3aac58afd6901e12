/* Drives the skytables C ABI for tests/tests/capi.rs: opens the file named
 * by argv[1] (mapped, and again from memory), checks the error paths, then
 * answers one query per stdin line and prints the results with 9 significant
 * digits (exact for floats), so the Rust test can compare bit for bit.
 *
 * Input lines: OP px py pz ax ay az bx by bz
 *   OP = radiance | srgb | disk | sun | trans | fog | irr
 *   (p: position or camera; a: view, direction, target or normal; b: sun)
 * After the last line: one "batch" line per radiance line (all views from
 * the first radiance line's position and sun), the same as "lutbatch" lines
 * (through per-frame lookup tables), one "tbatch" line per sun
 * line (transmittance to the top from each sun line's position along the
 * first sun line's direction) and one "fogbatch" line per fog line (all
 * targets from the first fog line's camera and sun), then the same as
 * "foglutbatch" lines (through per-frame grids); then the radiance views
 * and fog targets through per-frame handles ("framesky", "framefog").
 */
#include "skytables.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_LINES 4096

static void print3(const char *tag, const float v[3]) {
    printf("%s %.9g %.9g %.9g\n", tag, v[0], v[1], v[2]);
}

static unsigned char *read_file(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *buf = malloc((size_t)n);
    if (buf && fread(buf, 1, (size_t)n, f) != (size_t)n) {
        free(buf);
        buf = NULL;
    }
    fclose(f);
    *len = (size_t)n;
    return buf;
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: capi_check FILE < queries\n");
        return 2;
    }
    /* Error paths: a missing file, NULL arguments. */
    if (skytables_open("/nonexistent/sky.skytab") != NULL) return 10;
    if (strstr(skytables_last_error(), "cannot open") == NULL) return 11;
    if (skytables_open(NULL) != NULL) return 12;
    unsigned char junk[256] = {0};
    if (skytables_open_memory(junk, sizeof junk) != NULL) return 13;
    if (strstr(skytables_last_error(), "magic") == NULL) {
        fprintf(stderr, "unexpected error text: %s\n", skytables_last_error());
        return 14;
    }
    float v3[3] = {0, 0, 1}, out[3];
    if (skytables_radiance_xyz(NULL, v3, v3, v3, out) != -1) return 15;
    skytables_close(NULL);

    SkyTables *t = skytables_open(argv[1]);
    if (!t) {
        fprintf(stderr, "open: %s\n", skytables_last_error());
        return 3;
    }
    if (skytables_verify(t) != 0) return 16;
    if (skytables_radiance_xyz(t, v3, NULL, v3, out) != -1) return 17;
    size_t len = 0;
    unsigned char *bytes = read_file(argv[1], &len);
    if (!bytes) return 4;
    SkyTables *m = skytables_open_memory(bytes, len);
    free(bytes); /* the handle holds its own copy */
    if (!m) {
        fprintf(stderr, "open_memory: %s\n", skytables_last_error());
        return 5;
    }
    printf("radii %.9g %.9g\n", skytables_planet_radius_m(t), skytables_top_radius_m(t));

    static float radiance_views[MAX_LINES][3], fog_targets[MAX_LINES][3];
    static float sun_positions[MAX_LINES][3];
    float radiance_p[3], radiance_s[3], fog_c[3], fog_s[3], sun_s[3];
    size_t n_radiance = 0, n_fog = 0, n_sun = 0;
    char op[16];
    float p[3], a[3], b[3];
    while (scanf("%15s %f %f %f %f %f %f %f %f %f", op, &p[0], &p[1], &p[2], &a[0], &a[1],
                 &a[2], &b[0], &b[1], &b[2]) == 10) {
        float o1[3], o2[3], o3[3];
        if (strcmp(op, "radiance") == 0) {
            skytables_radiance_xyz(t, p, a, b, o1);
            skytables_radiance_xyz(m, p, a, b, o2);
            if (memcmp(o1, o2, sizeof o1) != 0) return 20;
            print3("radiance", o1);
            if (n_radiance == 0) {
                memcpy(radiance_p, p, sizeof p);
                memcpy(radiance_s, b, sizeof b);
            }
            if (n_radiance < MAX_LINES) memcpy(radiance_views[n_radiance++], a, sizeof a);
        } else if (strcmp(op, "srgb") == 0) {
            skytables_radiance_srgb(t, p, a, b, o1);
            print3("srgb", o1);
        } else if (strcmp(op, "disk") == 0) {
            skytables_sun_disk_xyz(t, p, a, b, o1);
            print3("disk", o1);
        } else if (strcmp(op, "sun") == 0) {
            skytables_sun_irradiance(t, p, b, o1);
            print3("sun", o1);
            if (n_sun == 0) memcpy(sun_s, b, sizeof b);
            if (n_sun < MAX_LINES) memcpy(sun_positions[n_sun++], p, sizeof p);
        } else if (strcmp(op, "trans") == 0) {
            skytables_transmittance(t, p, a, o1);
            print3("trans", o1);
        } else if (strcmp(op, "fog") == 0) {
            skytables_fog(t, p, a, b, o1, o2);
            print3("fog", o1);
            print3("fogt", o2);
            if (n_fog == 0) {
                memcpy(fog_c, p, sizeof p);
                memcpy(fog_s, b, sizeof b);
            }
            if (n_fog < MAX_LINES) memcpy(fog_targets[n_fog++], a, sizeof a);
        } else if (strcmp(op, "irr") == 0) {
            skytables_irradiance(t, p, a, b, o1, o3);
            print3("irr", o1);
            print3("irrsun", o3);
        } else {
            fprintf(stderr, "unknown op %s\n", op);
            return 6;
        }
    }
    static float batch_out[MAX_LINES][3], batch_t[MAX_LINES][3];
    if (n_radiance > 0) {
        if (skytables_radiance_xyz_batch(t, radiance_p, &radiance_views[0][0], n_radiance,
                                         radiance_s, &batch_out[0][0]) != 0)
            return 7;
        for (size_t i = 0; i < n_radiance; i++) print3("batch", batch_out[i]);
        if (skytables_radiance_xyz_lut_batch(t, radiance_p, &radiance_views[0][0], n_radiance,
                                             radiance_s, &batch_out[0][0]) != 0)
            return 16;
        for (size_t i = 0; i < n_radiance; i++) print3("lutbatch", batch_out[i]);
    }
    if (n_sun > 0) {
        if (skytables_transmittance_to_top_batch(t, &sun_positions[0][0], n_sun, sun_s,
                                                 &batch_out[0][0]) != 0)
            return 9;
        for (size_t i = 0; i < n_sun; i++) print3("tbatch", batch_out[i]);
    }
    if (n_fog > 0) {
        if (skytables_fog_batch(t, fog_c, &fog_targets[0][0], n_fog, fog_s, &batch_out[0][0],
                                &batch_t[0][0]) != 0)
            return 8;
        for (size_t i = 0; i < n_fog; i++) {
            print3("fogbatch", batch_out[i]);
            print3("fogbatcht", batch_t[i]);
        }
        if (skytables_fog_lut_batch(t, fog_c, &fog_targets[0][0], n_fog, fog_s, &batch_out[0][0],
                                    &batch_t[0][0]) != 0)
            return 17;
        for (size_t i = 0; i < n_fog; i++) {
            print3("foglutbatch", batch_out[i]);
            print3("foglutbatcht", batch_t[i]);
        }
    }
    /* Per-frame handles: the radiance views and fog targets again, in two
     * calls each (a frame answers any number of batches). */
    if (skytables_frame_new(NULL, radiance_p, radiance_s) != NULL) return 18;
    if (strstr(skytables_last_error(), "NULL") == NULL) return 19;
    skytables_frame_free(NULL);
    if (n_radiance > 0) {
        SkyTablesFrame *f = skytables_frame_new(t, radiance_p, radiance_s);
        if (f == NULL) return 20;
        size_t half = n_radiance / 2;
        if (skytables_frame_radiance_xyz(f, &radiance_views[0][0], half, &batch_out[0][0]) != 0 ||
            skytables_frame_radiance_xyz(f, &radiance_views[half][0], n_radiance - half,
                                         &batch_out[half][0]) != 0)
            return 21;
        if (skytables_frame_fog(f, NULL, 1, &batch_out[0][0], &batch_t[0][0]) != -1) return 22;
        for (size_t i = 0; i < n_radiance; i++) print3("framesky", batch_out[i]);
        if (n_sun > 0) {
            if (skytables_frame_sun_irradiance(f, &sun_positions[0][0], n_sun, &batch_out[0][0]) !=
                0)
                return 25;
            for (size_t i = 0; i < n_sun; i++) print3("framesun", batch_out[i]);
        }
        skytables_frame_free(f);
    }
    if (n_fog > 0) {
        SkyTablesFrame *f = skytables_frame_new(t, fog_c, fog_s);
        if (f == NULL) return 23;
        size_t half = n_fog / 2;
        if (skytables_frame_fog(f, &fog_targets[0][0], half, &batch_out[0][0], &batch_t[0][0]) !=
                0 ||
            skytables_frame_fog(f, &fog_targets[half][0], n_fog - half, &batch_out[half][0],
                                &batch_t[half][0]) != 0)
            return 24;
        skytables_frame_free(f);
        for (size_t i = 0; i < n_fog; i++) {
            print3("framefog", batch_out[i]);
            print3("framefogt", batch_t[i]);
        }
    }
    skytables_close(m);
    skytables_close(t);
    return 0;
}
