#version 330
// The flat ground's checker texture on the terrain, lit per pixel by the
// surface's normal, with a contour line every `contour` metres of height
// (a band of 8 % of the spacing between lines, at 0.37 of a step: level
// ground at a round height shows none), so that a gentle grade, which
// light alone barely shows, can be seen; the ground's fog. Lit and fogged
// in sRGB, as the flat ground is: two pow per pixel cost llvmpipe more
// than the rest of this shader.
uniform sampler2D tex;
uniform vec3 light_dir;
uniform vec3 eye;
uniform vec3 fog_colour;
uniform float contour;
in vec3 v_world;
in vec3 v_normal;
out vec4 f_colour;
void main() {
    vec3 base = texture(tex, v_world.xz / 10.0).rgb;
    float diffuse = max(dot(normalize(v_normal), -light_dir), 0.0);
    // level ground (diffuse 0.89) comes out as the flat ground's 0.977
    float lit = 0.977 + 0.9 * (diffuse - 0.894);
    float level = v_world.y / contour;
    float d = abs(fract(level - 0.37 + 0.5) - 0.5);
    float line = 1.0 - smoothstep(0.04, 0.04 + 1.5 * max(fwidth(level), 1e-4), d);
    vec3 c = base * lit * (1.0 - 0.18 * line);
    float fog = clamp((length(v_world - eye) - 30.0) / 220.0, 0.0, 1.0);
    f_colour = vec4(mix(c, fog_colour, fog), 1.0);
}
