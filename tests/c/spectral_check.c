/* Drives the skytables C ABI's per-channel calls for tests/tests/capi.rs:
 * opens the spectral file argv[1] and the colour file argv[2], checks the
 * error paths, prints the spectral file's channels, then answers one query
 * per stdin line on the spectral file and prints every channel with 9
 * significant digits (exact for floats), so the Rust test compares bit for
 * bit.
 *
 * Input lines: OP px py pz ax ay az bx by bz
 *   OP = radiance | disk | sun | trans | irr | fog
 *   (p: position or camera; a: view, direction, target or normal; b: sun)
 * Output: "channels N", one "wavelength c centre lo hi" per channel, then
 * per line "OP v0 ... vN-1" (fog: "fog" then "fogt" for the
 * transmittance), and for radiance and fog lines the colour call too
 * ("xyz x y z", "fogxyz x y z").
 */
#include "skytables.h"

#include <stdio.h>
#include <string.h>

#define MAX_CHANNELS 128

static void print_channels(const char *tag, const float *v, size_t n) {
    printf("%s", tag);
    for (size_t c = 0; c < n; c++) printf(" %.9g", v[c]);
    printf("\n");
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: spectral_check SPECTRAL COLOUR < queries\n");
        return 2;
    }
    SkyTables *t = skytables_open(argv[1]);
    SkyTables *colour = skytables_open(argv[2]);
    if (!t || !colour) {
        fprintf(stderr, "open: %s\n", skytables_last_error());
        return 3;
    }
    size_t n = skytables_channel_count(t);
    if (n == 0 || n > MAX_CHANNELS) return 10;
    if (skytables_channel_count(colour) != 3) return 11;
    if (skytables_channel_count(NULL) != 0) return 12;
    float nm[3], v3[3] = {0, 0, 1}, out[MAX_CHANNELS], out2[MAX_CHANNELS];
    /* A colour file has no wavelengths; a channel past the count none. */
    if (skytables_channel_wavelength_nm(colour, 0, nm) != -1) return 13;
    if (strstr(skytables_last_error(), "not a spectral channel") == NULL) return 14;
    if (skytables_channel_wavelength_nm(t, n, nm) != -1) return 15;
    if (skytables_channel_wavelength_nm(t, 0, NULL) != -1) return 16;
    if (skytables_radiance_channels(NULL, v3, v3, v3, out, n) != 0) return 17;
    if (skytables_radiance_channels(t, v3, NULL, v3, out, n) != 0) return 18;
    if (skytables_radiance_channels(t, v3, v3, v3, NULL, n) != 0) return 19;
    if (skytables_fog_channels(t, v3, v3, v3, out, NULL, n) != 0) return 20;
    /* A colour file answers its 3 channels; fewer outputs, as many. */
    if (skytables_radiance_channels(colour, v3, v3, v3, out, n) != 3) return 21;
    if (skytables_radiance_channels(t, v3, v3, v3, out, 2) != 2) return 22;
    printf("channels %zu\n", n);
    for (size_t c = 0; c < n; c++) {
        if (skytables_channel_wavelength_nm(t, c, nm) != 0) return 23;
        printf("wavelength %zu %.9g %.9g %.9g\n", c, nm[0], nm[1], nm[2]);
    }
    char op[16];
    float p[3], a[3], b[3];
    while (scanf("%15s %f %f %f %f %f %f %f %f %f", op, &p[0], &p[1], &p[2],
                 &a[0], &a[1], &a[2], &b[0], &b[1], &b[2]) == 10) {
        size_t got = 0;
        if (strcmp(op, "radiance") == 0) {
            got = skytables_radiance_channels(t, p, a, b, out, n);
            print_channels(op, out, got);
            if (skytables_radiance_xyz(t, p, a, b, out) != 0) return 30;
            print_channels("xyz", out, 3);
        } else if (strcmp(op, "disk") == 0) {
            got = skytables_sun_disk_channels(t, p, a, b, out, n);
            print_channels(op, out, got);
        } else if (strcmp(op, "sun") == 0) {
            got = skytables_sun_irradiance_channels(t, p, b, out, n);
            print_channels(op, out, got);
        } else if (strcmp(op, "trans") == 0) {
            got = skytables_transmittance_channels(t, p, a, out, n);
            print_channels(op, out, got);
        } else if (strcmp(op, "irr") == 0) {
            got = skytables_sky_irradiance_channels(t, p, a, b, out, n);
            print_channels(op, out, got);
        } else if (strcmp(op, "fog") == 0) {
            got = skytables_fog_channels(t, p, a, b, out, out2, n);
            print_channels("fog", out, got);
            print_channels("fogt", out2, got);
            if (skytables_fog(t, p, a, b, out, out2) != 0) return 31;
            print_channels("fogxyz", out, 3);
        } else {
            return 32;
        }
        if (got != n) return 33;
    }
    skytables_close(t);
    skytables_close(colour);
    return 0;
}
