#version 330 core
// The textured twin of head.vert, for a researcher's mesh whose material has a base colour
// texture: the same per-vertex (Gouraud) Blinn-Phong lighting, with the light split into a
// diffuse part, which textured.frag multiplies by the texture's colour per pixel, and a
// specular part, which it adds. head.vert stays as it is, so the built-in head keeps its pixels.
// Normal, occlusion, emissive and metallic-roughness textures are ignored, as in head.vert.

layout(location = 0) in vec3 position;
#ifdef NORMAL_LOC
layout(location = NORMAL_LOC) in vec3 normal;
#endif
#ifdef TEXCOORD_0_LOC
layout(location = TEXCOORD_0_LOC) in vec2 texcoord_0;
#endif
#ifdef COLOR_0_LOC
layout(location = COLOR_0_LOC) in vec4 color_0;
#endif
layout(location = INST_M_LOC) in mat4 inst_m;

struct DirectionalLight {
    vec3 color;
    float intensity;
    vec3 direction;
};

struct PointLight {
    vec3 color;
    float intensity;
    float range;
    vec3 position;
};

struct Material {
    vec3 emissive_factor;
#ifdef USE_METALLIC_MATERIAL
    vec4 base_color_factor;
    float metallic_factor;
    float roughness_factor;
#endif
#ifdef HAS_BASE_COLOR_TEX
    sampler2D base_color_texture;  // read in textured.frag; declared alike in both stages
#endif
};

uniform mat4 M;
uniform mat4 V;
uniform mat4 P;
uniform Material material;
uniform DirectionalLight directional_lights[MAX_DIRECTIONAL_LIGHTS];
uniform int n_directional_lights;
uniform PointLight point_lights[MAX_POINT_LIGHTS];
uniform int n_point_lights;
uniform vec3 cam_pos;
uniform vec3 ambient_light;

out vec2 uv;
out vec4 vertex_albedo;  // linear base colour factor times vertex colour; alpha as given
out vec3 diffuse_light;  // ambient plus each light's radiance times n.l
out vec3 specular_light;  // emissive plus each light's specular highlight

void main()
{
    mat4 model = M * inst_m;
    vec4 world = model * vec4(position, 1.0);
    gl_Position = P * V * world;
#ifdef TEXCOORD_0_LOC
    uv = texcoord_0;
#else
    uv = vec2(0.0);
#endif

    vec4 base_color = vec4(1.0);
    float roughness = 1.0;
#ifdef USE_METALLIC_MATERIAL
    base_color = material.base_color_factor;
    roughness = material.roughness_factor;
#endif
#ifdef COLOR_0_LOC
    base_color *= color_0;
#endif
    // Colours are sRGB; light them in linear space with head.vert's gamma 2 approximation.
    vertex_albedo = vec4(base_color.rgb * base_color.rgb, base_color.a);
    float shininess = mix(48.0, 4.0, roughness);
    float ks = 0.3 * (1.0 - roughness);

#ifdef NORMAL_LOC
    vec3 n = normalize(mat3(transpose(inverse(model))) * normal);
#else
    vec3 n = vec3(0.0, 0.0, 1.0);
#endif
    vec3 v = normalize(cam_pos - world.xyz);

    diffuse_light = ambient_light;
    specular_light = material.emissive_factor;
    for (int i = 0; i < n_directional_lights; i++) {
        vec3 l = -normalize(directional_lights[i].direction);
        vec3 radiance = directional_lights[i].color * directional_lights[i].intensity;
        float n_dot_l = max(dot(n, l), 0.0);
        vec3 h = normalize(l + v);
        diffuse_light += radiance * n_dot_l;
        specular_light += radiance * ks * pow(max(dot(n, h), 0.0), shininess) * step(1e-4, n_dot_l);
    }
    for (int i = 0; i < n_point_lights; i++) {
        vec3 to_light = point_lights[i].position - world.xyz;
        float dist2 = max(dot(to_light, to_light), 1e-6);
        vec3 radiance = point_lights[i].color * point_lights[i].intensity / dist2;
        vec3 l = to_light * inversesqrt(dist2);
        float n_dot_l = max(dot(n, l), 0.0);
        vec3 h = normalize(l + v);
        diffuse_light += radiance * n_dot_l;
        specular_light += radiance * ks * pow(max(dot(n, h), 0.0), shininess) * step(1e-4, n_dot_l);
    }
}
