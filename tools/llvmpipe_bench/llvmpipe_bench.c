/* Mesa llvmpipe's trilinear sampling rate, the baseline `tmu bench` quotes for the fast
 * functional path (issue 14): a GLES 3 context on EGL's surfaceless platform, a W x H
 * RGBA8 framebuffer, one full-screen triangle whose fragment shader samples a mipmapped
 * 1024 x 1024 RGBA8 texture with GL_LINEAR_MIPMAP_LINEAR (trilinear) on a receding ground
 * plane, so the LOD runs from magnification to the smallest levels, one sample a pixel.
 *
 *   llvmpipe_bench W H FRAMES
 *
 * prints `renderer <GL_RENDERER>` and `samples_per_s <rate>`; run it with
 * GALLIUM_DRIVER=llvmpipe and LP_NUM_THREADS=<threads> (0 for one thread in all: with 1,
 * llvmpipe rasterises on a worker thread beside the calling one). `tmu bench` builds and
 * runs it (`cc -O2 ... -lEGL -lGLESv2`). Exits non-zero with a one-line reason when EGL or
 * GLES cannot give it the context. */
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES3/gl3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static void fail(const char *what) {
    fprintf(stderr, "llvmpipe_bench: %s\n", what);
    exit(1);
}

static GLuint shader(GLenum kind, const char *src) {
    GLuint s = glCreateShader(kind);
    glShaderSource(s, 1, &src, NULL);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[512];
        glGetShaderInfoLog(s, sizeof log, NULL, log);
        fprintf(stderr, "llvmpipe_bench: shader: %s\n", log);
        exit(1);
    }
    return s;
}

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

int main(int argc, char **argv) {
    if (argc != 4) fail("usage: llvmpipe_bench W H FRAMES");
    int w = atoi(argv[1]), h = atoi(argv[2]), frames = atoi(argv[3]);
    if (w <= 0 || h <= 0 || frames <= 0 || w > 16384 || h > 16384) fail("W and H must be 1..16384, FRAMES positive");

    PFNEGLGETPLATFORMDISPLAYEXTPROC get_display =
        (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    if (!get_display) fail("no eglGetPlatformDisplayEXT");
    EGLDisplay dpy = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
    if (dpy == EGL_NO_DISPLAY || !eglInitialize(dpy, NULL, NULL)) fail("no surfaceless EGL display (Mesa's libegl-mesa0)");
    if (!eglBindAPI(EGL_OPENGL_ES_API)) fail("eglBindAPI(GLES) failed");
    const EGLint cfg_attrs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_NONE};
    EGLConfig cfg;
    EGLint n = 0;
    if (!eglChooseConfig(dpy, cfg_attrs, &cfg, 1, &n) || n < 1) fail("no GLES 3 EGL config");
    const EGLint ctx_attrs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_NONE};
    EGLContext ctx = eglCreateContext(dpy, cfg, EGL_NO_CONTEXT, ctx_attrs);
    if (ctx == EGL_NO_CONTEXT) fail("no GLES 3 context");
    if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) fail("no surfaceless context");

    GLuint fbo, rb;
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glGenRenderbuffers(1, &rb);
    glBindRenderbuffer(GL_RENDERBUFFER, rb);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) fail("framebuffer incomplete");

    /* A procedural 1024 x 1024 texture: checks with a gradient, so no level is flat. */
    const int ts = 1024;
    unsigned char *px = malloc((size_t)ts * ts * 4);
    if (!px) fail("out of memory");
    for (int y = 0; y < ts; y++)
        for (int x = 0; x < ts; x++) {
            unsigned char *p = px + ((size_t)y * ts + x) * 4;
            int check = ((x >> 5) ^ (y >> 5)) & 1;
            p[0] = (unsigned char)(check ? 230 : x >> 2);
            p[1] = (unsigned char)(y >> 2);
            p[2] = (unsigned char)((x ^ y) & 255);
            p[3] = 255;
        }
    GLuint tex;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, ts, ts, 0, GL_RGBA, GL_UNSIGNED_BYTE, px);
    free(px);
    glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);

    const char *vs = "#version 300 es\n"
                     "void main() {\n"
                     "  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));\n"
                     "  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);\n"
                     "}\n";
    const char *fs = "#version 300 es\n"
                     "precision highp float;\n"
                     "uniform sampler2D tex;\n"
                     "uniform vec2 size;\n"
                     "out vec4 colour;\n"
                     "void main() {\n"
                     "  vec2 p = gl_FragCoord.xy / size;\n"
                     "  float z = 1.0 / (0.02 + p.y);\n"
                     "  colour = texture(tex, vec2((p.x - 0.5) * z, z) * 0.5);\n"
                     "}\n";
    GLuint prog = glCreateProgram();
    glAttachShader(prog, shader(GL_VERTEX_SHADER, vs));
    glAttachShader(prog, shader(GL_FRAGMENT_SHADER, fs));
    glLinkProgram(prog);
    GLint ok = 0;
    glGetProgramiv(prog, GL_LINK_STATUS, &ok);
    if (!ok) fail("program did not link");
    glUseProgram(prog);
    glUniform1i(glGetUniformLocation(prog, "tex"), 0);
    glUniform2f(glGetUniformLocation(prog, "size"), (float)w, (float)h);
    GLuint vao;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glViewport(0, 0, w, h);

    unsigned char probe[4];
    /* Warm-up: shader compilation and the first frame's allocations are not timed. */
    for (int i = 0; i < 2; i++) glDrawArrays(GL_TRIANGLES, 0, 3);
    glReadPixels(0, 0, 1, 1, GL_RGBA, GL_UNSIGNED_BYTE, probe);
    double t0 = now();
    for (int i = 0; i < frames; i++) {
        glDrawArrays(GL_TRIANGLES, 0, 3);
        /* Each frame finished before the next: within one scene llvmpipe drops a tile's
         * earlier commands once an opaque triangle covers it, so frames drawn back to back
         * would be shaded once. */
        glReadPixels(0, 0, 1, 1, GL_RGBA, GL_UNSIGNED_BYTE, probe);
    }
    double t = now() - t0;
    if (glGetError() != GL_NO_ERROR) fail("a GL call failed");
    printf("renderer %s\n", (const char *)glGetString(GL_RENDERER));
    printf("samples_per_s %.0f\n", (double)w * h * frames / t);
    return 0;
}
