/* One sky query from C: the radiance and luminance seen from the ground,
 * sun at zenith 30 deg, view at zenith 45 deg and 90 deg azimuth from the
 * sun (the same geometry as `sky-bake query` with its defaults).
 *
 *   cargo rustc -p skytables-runtime --release --features capi --crate-type staticlib
 *   cc -I runtime/include runtime/examples/query.c \
 *      target/release/libskytables_runtime.a -lpthread -ldl -lm -o query
 *   ./query tables/earth.skytab
 */
#include "skytables.h"

#include <math.h>
#include <stdio.h>

int main(int argc, char **argv) {
    const char *path = argc > 1 ? argv[1] : "tables/earth.skytab";
    SkyTables *sky = skytables_open(path);
    if (!sky) {
        fprintf(stderr, "%s\n", skytables_last_error());
        return 1;
    }
    const double deg = 3.14159265358979323846 / 180.0;
    /* Planet-centred frame with the viewer on the +z axis: local east-
     * north-up is then x, y, z. The sun's azimuth is 0 (toward +x). */
    float position[3] = {0.0f, 0.0f, skytables_planet_radius_m(sky) + 0.0f};
    float to_sun[3] = {(float)sin(30 * deg), 0.0f, (float)cos(30 * deg)};
    float view[3] = {(float)(sin(45 * deg) * cos(90 * deg)), (float)(sin(45 * deg) * sin(90 * deg)),
                     (float)cos(45 * deg)};
    float xyz[3], rgb[3], sun[3];
    skytables_radiance_xyz(sky, position, view, to_sun, xyz);
    skytables_radiance_srgb(sky, position, view, to_sun, rgb);
    skytables_sun_irradiance(sky, position, to_sun, sun);
    printf("radiance XYZ  %.6g %.6g %.6g W m-2 sr-1\n", xyz[0], xyz[1], xyz[2]);
    printf("linear sRGB   %.6g %.6g %.6g W m-2 sr-1\n", rgb[0], rgb[1], rgb[2]);
    printf("luminance     %.6g cd m-2\n", 683.0 * xyz[1]);
    printf("sun XYZ       %.6g %.6g %.6g W m-2\n", sun[0], sun[1], sun[2]);
    skytables_close(sky);
    return 0;
}
