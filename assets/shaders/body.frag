#version 330
// Lit in linear space (colours are sRGB), one directional light plus
// ambient, faint distance fog; flat_mode = 1 gives the plain colour (tests).
uniform vec3 light_dir;
uniform float flat_mode;
uniform vec3 eye;
uniform vec3 fog_colour;
in vec3 v_normal;
in vec3 v_colour;
in vec3 v_world;
out vec4 f_colour;
void main() {
    if (flat_mode > 0.5) {
        f_colour = vec4(v_colour, 1.0);
        return;
    }
    vec3 n = normalize(v_normal);
    vec3 base = pow(v_colour, vec3(2.2));
    float diffuse = max(dot(n, -light_dir), 0.0);
    vec3 v = normalize(eye - v_world);
    vec3 h = normalize(v - light_dir);
    float spec = pow(max(dot(n, h), 0.0), 32.0) * 0.25;
    vec3 lin = base * (0.28 + 0.9 * diffuse) + vec3(spec);
    float fog = clamp((length(v_world - eye) - 60.0) / 240.0, 0.0, 1.0);
    lin = mix(lin, pow(fog_colour, vec3(2.2)), fog);
    f_colour = vec4(pow(lin, vec3(1.0 / 2.2)), 1.0);
}
