#version 330
// The course's scenery (world coordinates), lit per vertex: it covers much
// of the screen, and lighting it per pixel as the bicycle is cost llvmpipe
// about 14 ms a frame at 720p on the town loop. Diffuse and ambient in
// linear space, the body shader's fog; no highlight.
uniform mat4 mvp;
uniform vec3 light_dir;
uniform vec3 eye;
uniform vec3 fog_colour;
in vec3 in_pos;
in vec3 in_normal;
in vec3 in_colour;
out vec3 v_colour;
void main() {
    vec3 base = pow(in_colour, vec3(2.2));
    float diffuse = max(dot(normalize(in_normal), -light_dir), 0.0);
    vec3 lin = base * (0.28 + 0.9 * diffuse);
    float fog = clamp((length(in_pos - eye) - 60.0) / 240.0, 0.0, 1.0);
    lin = mix(lin, pow(fog_colour, vec3(2.2)), fog);
    v_colour = pow(lin, vec3(1.0 / 2.2));
    gl_Position = mvp * vec4(in_pos, 1.0);
}
