/*
 * volpack_bench.c -- VolPack (shear-warp, Lacroute & Levoy 1994) on the
 * volumes and views of `make bench-peers` (bench/peers/bench_peers.py).
 *
 *   volpack_bench MODE RAW NX NY NZ SIZE RX RY RZ FRAMES [OUT.pgm]
 *
 * MODE: raw-octree  (vpRenderRawVolume with a min-max octree),
 *       classified  (vpClassifyVolume once, vpRenderClassifiedVolume),
 *       dynamic     (every frame a new volume: normals, octree, render).
 * RAW: NX*NY*NZ unsigned bytes, x fastest. SIZE: square image side.
 * RX RY RZ: cube3's rotation (degrees, world = Rz*Ry*Rx*object).
 *
 * The scene is cube3's bench scene: opacity 0 below 80, a ramp to 0.75 at
 * 100, 0.75 above; white; one light, Phong ambient 0.2, diffuse 0.7,
 * specular 0.3, exponent 16; the volume's diagonal fits the image.
 * VolPack's own settings: rays stop at opacity 0.95 (VP_MAX_RAY_OPACITY,
 * its documented typical value) and voxels below opacity 0.002 are
 * skipped (VP_MIN_VOXEL_OPACITY; the ramp's smallest non-zero step is
 * 0.0375). Normals are VolPack's own (vpVolumeNormals: central
 * differences, 13-bit encoded).
 *
 * Prints one JSON line: {"mode", "prep_ms", "frame_ms": [...]} where
 * prep_ms is the per-volume preprocessing (normals + octree, or normals +
 * classification) and frame_ms the frames after it (each including its
 * shade table). Errors go to stderr with exit status 1 or 2.
 */

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include <time.h>
#include <volpack.h>

typedef struct {
    unsigned short normal;
    unsigned char density;
    unsigned char gradient;
} Voxel;

#define NORMAL_FIELD 0
#define DENSITY_FIELD 1
#define GRADIENT_FIELD 2

static double now_ms(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

static void check(vpContext *vpc, vpResult r, const char *what) {
    if (r != VP_OK) {
        fprintf(stderr, "volpack_bench: %s: %s\n", what, vpGetErrorString(vpGetError(vpc)));
        exit(1);
    }
}

static float density_ramp[VP_SCALAR_MAX + 1];
static float shade_table[VP_NORM_MAX + 1];

/* Normals (and the octree or the classified volume) for `density`. */
static void prepare(vpContext *vpc, unsigned char *density, int n, int classified) {
    check(vpc, vpVolumeNormals(vpc, density, n, DENSITY_FIELD, GRADIENT_FIELD, NORMAL_FIELD),
          "vpVolumeNormals");
    if (classified) {
        check(vpc, vpClassifyVolume(vpc), "vpClassifyVolume");
    } else {
        check(vpc, vpMinMaxOctreeThreshold(vpc, 0, 4), "vpMinMaxOctreeThreshold");
        check(vpc, vpCreateMinMaxOctree(vpc, 0, 4), "vpCreateMinMaxOctree");
    }
}

static void view(vpContext *vpc, double rx, double ry, double rz) {
    /* VolPack multiplies on the right (as OpenGL): z, y, x gives Rz*Ry*Rx. */
    check(vpc, vpCurrentMatrix(vpc, VP_MODEL), "vpCurrentMatrix");
    check(vpc, vpIdentityMatrix(vpc), "vpIdentityMatrix");
    check(vpc, vpRotate(vpc, VP_Z_AXIS, rz), "vpRotate z");
    check(vpc, vpRotate(vpc, VP_Y_AXIS, ry), "vpRotate y");
    check(vpc, vpRotate(vpc, VP_X_AXIS, rx), "vpRotate x");
    /* VolPack's viewer looks down -z, cube3's along +z: turn the view. */
    check(vpc, vpCurrentMatrix(vpc, VP_VIEW), "vpCurrentMatrix");
    check(vpc, vpIdentityMatrix(vpc), "vpIdentityMatrix");
    check(vpc, vpRotate(vpc, VP_X_AXIS, 180.0), "vpRotate view");
    check(vpc, vpCurrentMatrix(vpc, VP_MODEL), "vpCurrentMatrix");
}

int main(int argc, char **argv) {
    if (argc < 11) {
        fprintf(stderr,
                "usage: volpack_bench raw-octree|classified|dynamic RAW NX NY NZ SIZE RX RY RZ FRAMES [OUT.pgm]\n");
        return 2;
    }
    const char *mode = argv[1];
    int classified = !strcmp(mode, "classified");
    int dynamic = !strcmp(mode, "dynamic");
    if (!classified && !dynamic && strcmp(mode, "raw-octree")) {
        fprintf(stderr, "volpack_bench: mode %s: allowed raw-octree, classified, dynamic\n", mode);
        return 2;
    }
    int nx = atoi(argv[3]), ny = atoi(argv[4]), nz = atoi(argv[5]), size = atoi(argv[6]);
    double rx = atof(argv[7]), ry = atof(argv[8]), rz = atof(argv[9]);
    int frames = atoi(argv[10]);
    if (nx < 2 || ny < 2 || nz < 2 || nx > 4096 || ny > 4096 || nz > 4096 || size < 1 ||
        size > 8192 || frames < 1) {
        fprintf(stderr, "volpack_bench: bad dims, size or frames\n");
        return 2;
    }
    long n = (long)nx * ny * nz;
    unsigned char *density = malloc(n);
    Voxel *vox = malloc(n * sizeof(Voxel));
    unsigned char *image = malloc((size_t)size * size);
    if (!density || !vox || !image) {
        fprintf(stderr, "volpack_bench: out of memory\n");
        return 1;
    }
    FILE *f = fopen(argv[2], "rb");
    if (!f || fread(density, 1, n, f) != (size_t)n) {
        fprintf(stderr, "volpack_bench: %s: cannot read %ld bytes\n", argv[2], n);
        return 1;
    }
    fclose(f);

    vpContext *vpc = vpCreateContext();
    check(vpc, vpSetVolumeSize(vpc, nx, ny, nz), "vpSetVolumeSize");
    check(vpc, vpSetVoxelSize(vpc, sizeof(Voxel), 3, 1, 1), "vpSetVoxelSize");
    check(vpc, vpSetVoxelField(vpc, NORMAL_FIELD, 2, 0, VP_NORM_MAX), "normal field");
    check(vpc, vpSetVoxelField(vpc, DENSITY_FIELD, 1, 2, VP_SCALAR_MAX), "density field");
    check(vpc, vpSetVoxelField(vpc, GRADIENT_FIELD, 1, 3, VP_GRAD_MAX), "gradient field");
    check(vpc, vpSetRawVoxels(vpc, vox, n * sizeof(Voxel), sizeof(Voxel), nx * sizeof(Voxel),
                              (long)nx * ny * sizeof(Voxel)),
          "vpSetRawVoxels");
    int rxp[4] = {0, 80, 100, 255};
    float ryp[4] = {0.0f, 0.0f, 0.75f, 0.75f};
    check(vpc, vpRamp(density_ramp, sizeof(float), 4, rxp, ryp), "vpRamp");
    check(vpc, vpSetClassifierTable(vpc, 0, DENSITY_FIELD, density_ramp, sizeof(density_ramp)),
          "vpSetClassifierTable");
    check(vpc, vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.002), "VP_MIN_VOXEL_OPACITY");
    check(vpc, vpSetd(vpc, VP_MAX_RAY_OPACITY, 0.95), "VP_MAX_RAY_OPACITY");
    check(vpc, vpSetLookupShader(vpc, 1, 1, NORMAL_FIELD, shade_table, sizeof(shade_table), 0,
                                 NULL, 0),
          "vpSetLookupShader");
    check(vpc, vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES, 0.2, 0.2, 0.2), "ka");
    check(vpc, vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_BOTH_SIDES, 0.7, 0.7, 0.7), "kd");
    check(vpc, vpSetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR, VP_BOTH_SIDES, 0.3, 0.3, 0.3), "ks");
    check(vpc, vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS, VP_BOTH_SIDES, 16.0, 0, 0), "n");
    check(vpc, vpEnable(vpc, VP_LIGHT_BOTH_SIDES, 1), "two-sided light");
    check(vpc, vpSetImage(vpc, image, size, size, size, VP_LUMINANCE), "vpSetImage");
    /* The diagonal fits the image. VolPack puts the volume in the unit cube
       (corners at -0.5 and 0.5 along every axis, whatever the extents:
       vpCurrentMatrix(3)), so its diagonal is sqrt(3) there; cube3's
       peer volumes are cubes, where that is cube3's convention too. */
    double h = 0.5 * sqrt(3.0);
    check(vpc, vpCurrentMatrix(vpc, VP_PROJECT), "vpCurrentMatrix");
    check(vpc, vpIdentityMatrix(vpc), "vpIdentityMatrix");
    check(vpc, vpWindow(vpc, VP_PARALLEL, -h, h, -h, h, -h, h), "vpWindow");
    view(vpc, rx, ry, rz);
    /* The light, in eye space as cube3's (0.4, 0.5, 1) towards the viewer:
       VolPack's direction points from the light to the object, and is
       transformed by the model matrix, so set it with the model matrix
       the identity. */
    check(vpc, vpCurrentMatrix(vpc, VP_MODEL), "vpCurrentMatrix");
    check(vpc, vpIdentityMatrix(vpc), "vpIdentityMatrix");
    check(vpc, vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, -0.4, -0.5, -1.0), "light");
    view(vpc, rx, ry, rz);

    double t0 = now_ms();
    if (!dynamic) prepare(vpc, density, (int)n, classified);
    double prep = now_ms() - t0;
    printf("{\"mode\": \"%s\", \"prep_ms\": %.3f, \"frame_ms\": [", mode, dynamic ? 0.0 : prep);
    for (int i = 0; i < frames; i++) {
        double t = now_ms();
        if (dynamic) {
            check(vpc, vpDestroyMinMaxOctree(vpc), "vpDestroyMinMaxOctree");
            prepare(vpc, density, (int)n, 0);
        }
        check(vpc, vpShadeTable(vpc), "vpShadeTable");
        if (classified)
            check(vpc, vpRenderClassifiedVolume(vpc), "vpRenderClassifiedVolume");
        else
            check(vpc, vpRenderRawVolume(vpc), "vpRenderRawVolume");
        printf("%s%.3f", i ? ", " : "", now_ms() - t);
    }
    printf("]}\n");
    if (argc > 11) {
        FILE *o = fopen(argv[11], "wb");
        if (!o) {
            fprintf(stderr, "volpack_bench: cannot write %s\n", argv[11]);
            return 1;
        }
        fprintf(o, "P5\n%d %d\n255\n", size, size);
        fwrite(image, 1, (size_t)size * size, o);
        fclose(o);
    }
    vpDestroyContext(vpc);
    return 0;
}
