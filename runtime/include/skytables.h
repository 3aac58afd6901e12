/* skytables C ABI: sky, sun, fog and skylight from baked *.skytab tables.
 *
 * Build the library with the `capi` feature:
 *   cargo rustc -p skytables-runtime --release --features capi --crate-type staticlib
 * (or --crate-type cdylib) and link target/release/libskytables_runtime.a
 * together with -lpthread -ldl -lm.
 *
 * Frames and units: positions are planet-centred, metres; directions are
 * 3-vectors (normalised by the library) pointing away from the viewer
 * (views) or toward the sun (to_sun). Arrays are float[3]. Radiance is CIE
 * XYZ (or linear sRGB where named) in W m^-2 sr^-1; irradiance W m^-2;
 * luminance cd m^-2. A planet-centred position at altitude h straight
 * above the origin is {0, 0, skytables_planet_radius_m(t) + h}.
 *
 * Errors: open calls return NULL and calls returning int return -1 on a
 * bad argument (a NULL pointer); skytables_last_error() then tells why.
 * After a successful open no query can fail on finite or non-finite
 * inputs: NaN, infinite, zero or below-ground inputs give finite, clamped
 * answers. Clamping: a position with a NaN component reads as the ground
 * at the north pole; one below the ground as on the ground; one farther
 * out than 1e9 m from the planet's centre (1e20, or +infinity on a
 * component) as at 1e9 m along its own direction, in space; zero or NaN
 * directions as straight up. Handles may be shared between threads for
 * queries; the last error is per thread.
 */
#ifndef SKYTABLES_H
#define SKYTABLES_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* An opened table file. */
typedef struct SkyTables SkyTables;

/* Memory-maps and validates a file; NULL on failure. */
SkyTables *skytables_open(const char *path);
/* Validates tables in memory (copied; free yours afterwards); NULL on failure. */
SkyTables *skytables_open_memory(const uint8_t *bytes, size_t len);
/* Closes a handle; NULL is ignored. */
void skytables_close(SkyTables *tables);
/* The last error on this thread as text ("" if none), NUL-terminated,
 * owned by the library: do not free it. It stays valid and unchanged
 * until the next call that fails on the same thread (a successful call
 * leaves it as it was) or until the thread exits; copy it to keep it
 * longer. */
const char *skytables_last_error(void);
/* Checks every section's checksum: 0 if intact, -1 otherwise. */
int skytables_verify(const SkyTables *tables);

/* Planet (ground) and top-of-atmosphere radii, m (0 for NULL). */
float skytables_planet_radius_m(const SkyTables *tables);
float skytables_top_radius_m(const SkyTables *tables);

/* Sky radiance from `position` along `view`, sun along `to_sun`; views
 * that meet the ground see the lit Lambertian ground. Not the sun disk. */
int skytables_radiance_xyz(const SkyTables *tables, const float position[3],
                           const float view[3], const float to_sun[3],
                           float out_xyz[3]);
int skytables_radiance_srgb(const SkyTables *tables, const float position[3],
                            const float view[3], const float to_sun[3],
                            float out_rgb[3]);
/* `count` views (3*count floats) from one position: out_xyz 3*count floats.
 * Identical to the single calls, four views at a time; from 256 views the
 * call prepares the viewer's part once (a per-call SkyView), so pass a
 * frame's pixels in one call. */
int skytables_radiance_xyz_batch(const SkyTables *tables,
                                 const float position[3], const float *views,
                                 size_t count, const float to_sun[3],
                                 float *out_xyz);
/* skytables_radiance_xyz_batch through per-frame lookup tables (a per-call
 * SkyLut, about 36 us to prepare for the default file): about 1.7x faster
 * per view than the batch above, within 5e-5 (relative) of the single calls
 * instead of bit-identical. Pass a frame's pixels in one call. */
int skytables_radiance_xyz_lut_batch(const SkyTables *tables,
                                     const float position[3], const float *views,
                                     size_t count, const float to_sun[3],
                                     float *out_xyz);

/* The sun disk with limb darkening, attenuated along `view` (0 outside it). */
int skytables_sun_disk_xyz(const SkyTables *tables, const float position[3],
                           const float view[3], const float to_sun[3],
                           float out_xyz[3]);
/* Solar irradiance on a surface facing the sun at `position` (sun colour). */
int skytables_sun_irradiance(const SkyTables *tables, const float position[3],
                             const float to_sun[3], float out_xyz[3]);
/* Transmittance along `dir` to the ground or the top of the atmosphere. */
int skytables_transmittance(const SkyTables *tables, const float position[3],
                            const float dir[3], float out[3]);
/* Transmittance to the top of the atmosphere from `count` positions
 * (3*count floats) along one `dir` (0 where the ray meets the ground): the
 * factor of skytables_sun_irradiance for many objects; out 3*count floats.
 * Four positions at a time. */
int skytables_transmittance_to_top_batch(const SkyTables *tables,
                                         const float *positions, size_t count,
                                         const float dir[3], float *out);

/* Aerial perspective between a camera and a target point: the light
 * scattered in between (XYZ) and the transmittance that multiplies the
 * target's own radiance. */
int skytables_fog(const SkyTables *tables, const float camera[3],
                  const float target[3], const float to_sun[3],
                  float out_inscatter_xyz[3], float out_transmittance[3]);
/* `count` targets (3*count floats); outputs 3*count floats each.
 * Identical to the single calls; the camera's part is computed once per
 * call (from 256 targets through a per-call FogView). */
int skytables_fog_batch(const SkyTables *tables, const float camera[3],
                        const float *targets, size_t count,
                        const float to_sun[3], float *out_inscatter_xyz,
                        float *out_transmittance);
/* skytables_fog_batch through per-frame grids read four wide (a per-call
 * FogLut): about 1.7x faster per target, within 2e-4 of the single calls
 * instead of bit-identical. Pass a frame's terrain points in one call. */
int skytables_fog_lut_batch(const SkyTables *tables, const float camera[3],
                            const float *targets, size_t count,
                            const float to_sun[3], float *out_inscatter_xyz,
                            float *out_transmittance);

/* Irradiance on a surface with unit `normal`: from the sky (the directional
 * transmittance voxels) and from the sun (direct, cosine-weighted). */
int skytables_irradiance(const SkyTables *tables, const float position[3],
                         const float normal[3], const float to_sun[3],
                         float out_sky_xyz[3], float out_sun_xyz[3]);

/* Channels. Every call above answers colour (CIE XYZ, or linear sRGB
 * where named); a spectral file folds its channels to colour with the
 * weights it stores. The calls below answer each of the file's channels:
 * 3 for an XYZ or sRGB file, one per wavelength for a spectral file
 * (W m^-2 sr^-1 nm^-1 for radiance, W m^-2 nm^-1 for irradiance). Each
 * writes min(count, skytables_channel_count) floats to its output(s)
 * and returns that number, or 0 for a NULL argument. */
size_t skytables_channel_count(const SkyTables *tables);
/* A spectral file's channel: its wavelength's centre and its bin's lower
 * and upper edge, nm. -1 for a colour file or a channel past the count. */
int skytables_channel_wavelength_nm(const SkyTables *tables, size_t channel,
                                    float out_nm[3]);
size_t skytables_radiance_channels(const SkyTables *tables,
                                   const float position[3],
                                   const float view[3], const float to_sun[3],
                                   float *out, size_t count);
size_t skytables_sun_disk_channels(const SkyTables *tables,
                                   const float position[3],
                                   const float view[3], const float to_sun[3],
                                   float *out, size_t count);
size_t skytables_sun_irradiance_channels(const SkyTables *tables,
                                         const float position[3],
                                         const float to_sun[3], float *out,
                                         size_t count);
/* Per channel at its wavelength (a spectral file's are not
 * sunlight-weighted; skytables_transmittance's XYZ are). */
size_t skytables_transmittance_channels(const SkyTables *tables,
                                        const float position[3],
                                        const float dir[3], float *out,
                                        size_t count);
size_t skytables_sky_irradiance_channels(const SkyTables *tables,
                                         const float position[3],
                                         const float normal[3],
                                         const float to_sun[3], float *out,
                                         size_t count);
size_t skytables_fog_channels(const SkyTables *tables, const float camera[3],
                              const float target[3], const float to_sun[3],
                              float *out_inscatter, float *out_transmittance,
                              size_t count);

/* Per-frame lookup tables of one camera and sun (a SkyLut and a FogLut,
 * about 60 us to make for the default file): for renderers that query a
 * frame in many batches (tiles, scan lines, several threads at once; a
 * frame is immutable once made). NULL on a NULL argument. Free every frame
 * before closing its tables. */
typedef struct SkyTablesFrame SkyTablesFrame;
SkyTablesFrame *skytables_frame_new(const SkyTables *tables,
                                    const float camera[3],
                                    const float to_sun[3]);
/* As skytables_radiance_xyz_lut_batch from the frame's camera and sun. */
int skytables_frame_radiance_xyz(const SkyTablesFrame *frame,
                                 const float *views, size_t count,
                                 float *out_xyz);
/* As skytables_fog_lut_batch from the frame's camera and sun. */
int skytables_frame_fog(const SkyTablesFrame *frame, const float *targets,
                        size_t count, float *out_inscatter_xyz,
                        float *out_transmittance);
/* The sun's colour at `count` positions (3*count floats) with the frame's
 * sun: as skytables_sun_irradiance at each, four positions at a time. */
int skytables_frame_sun_irradiance(const SkyTablesFrame *frame,
                                   const float *positions, size_t count,
                                   float *out_xyz);
void skytables_frame_free(SkyTablesFrame *frame);

#ifdef __cplusplus
}
#endif

#endif /* SKYTABLES_H */
