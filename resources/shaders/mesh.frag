#version 330 core
// A key light from the upper front left, a weak rim from behind and a sky/ground ambient.
in vec3 v_normal;
in vec3 v_world;
in vec2 v_uv;
uniform vec4 u_color;
uniform bool u_textured;
uniform sampler2D u_texture;
uniform vec3 u_eye;
out vec4 frag_color;

void main() {
    vec3 n = normalize(v_normal);
    vec3 view = normalize(u_eye - v_world);
    if (dot(n, view) < 0.0) n = -n;  // two-sided: some avatars have open or flipped shells
    vec3 key = normalize(vec3(-0.4, 0.8, 0.6));
    vec3 rim = normalize(vec3(0.5, 0.3, -0.8));
    float ambient = mix(0.28, 0.42, 0.5 + 0.5 * n.y);
    float diffuse = 0.75 * max(dot(n, key), 0.0) + 0.2 * max(dot(n, rim), 0.0);
    vec3 h = normalize(key + view);
    float spec = 0.12 * pow(max(dot(n, h), 0.0), 32.0);
    // glTF's base colour texture is sRGB; light it in linear space
    vec4 base = u_color;
    if (u_textured) base *= vec4(pow(texture(u_texture, v_uv).rgb, vec3(2.2)), texture(u_texture, v_uv).a);
    vec3 rgb = base.rgb * (ambient + diffuse) + vec3(spec);
    frag_color = vec4(pow(rgb, vec3(1.0 / 1.15)), base.a);
}
