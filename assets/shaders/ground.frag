#version 330
// Mipmapped checker/grid (10 m texture tile) fading into the horizon colour
// with distance, so the far ground does not shimmer.
uniform sampler2D tex;
uniform vec3 eye;
uniform vec3 fog_colour;
in vec3 v_world;
out vec4 f_colour;
void main() {
    vec3 c = pow(texture(tex, v_world.xz / 10.0).rgb, vec3(2.2));
    float d = length(v_world - eye);
    float fog = clamp((d - 30.0) / 220.0, 0.0, 1.0);
    c = mix(c * 0.95, pow(fog_colour, vec3(2.2)), fog);
    f_colour = vec4(pow(c, vec3(1.0 / 2.2)), 1.0);
}
