#version 330
uniform vec3 zenith;
uniform vec3 horizon;
in vec3 v_dir;
out vec4 f_colour;
void main() {
    float up = clamp(normalize(v_dir).y, 0.0, 1.0);
    vec3 c = mix(pow(horizon, vec3(2.2)), pow(zenith, vec3(2.2)), pow(up, 0.6));
    f_colour = vec4(pow(c, vec3(1.0 / 2.2)), 1.0);
}
