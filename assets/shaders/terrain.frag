#version 330
// The flat ground's checker texture on the terrain, lit per pixel by the
// surface's normal (diffuse and ambient, as the scenery), with a contour
// line every `contour` metres of height (a band of 8 % of the spacing
// between lines, at 0.37 of a step: level ground at a round height shows
// none), so that a gentle grade, which light alone barely shows, can be
// seen; the ground's fog.
uniform sampler2D tex;
uniform vec3 light_dir;
uniform vec3 eye;
uniform vec3 fog_colour;
uniform float contour;
in vec3 v_world;
in vec3 v_normal;
out vec4 f_colour;
void main() {
    vec3 base = pow(texture(tex, v_world.xz / 10.0).rgb, vec3(2.2));
    vec3 n = normalize(v_normal);
    float diffuse = max(dot(n, -light_dir), 0.0);
    // lit relative to level ground (which the flat ground shows unlit)
    vec3 lin = base * (0.35 + 0.75 * diffuse);
    float level = v_world.y / contour;
    float width = max(fwidth(level), 1e-4);
    float d = abs(fract(level - 0.37 + 0.5) - 0.5);
    float line = 1.0 - smoothstep(0.04, 0.04 + 1.5 * width, d);
    lin *= 1.0 - 0.3 * line;
    vec3 c = pow(lin, vec3(1.0 / 2.2));
    float fog = clamp((length(v_world - eye) - 30.0) / 220.0, 0.0, 1.0);
    f_colour = vec4(mix(c, fog_colour, fog), 1.0);
}
