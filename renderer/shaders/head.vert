#version 330 core
// Per-vertex (Gouraud) Blinn-Phong lighting, a cheap replacement for pyrender's mesh.vert and
// physically based mesh.frag.
//
// On Mesa's software rasteriser (llvmpipe) per-pixel lighting dominates the frame time: pyrender's
// PBR shader costs about three times the bare rasterisation of a head-sized object. A head of a
// few thousand vertices lit per vertex looks the same at 480 px and costs almost nothing. The
// shader reads the uniforms pyrender binds for every lit mesh (directional and point lights,
// ambient light, camera position, the material's base colour, roughness and emissive factor,
// per-vertex colours), so a scene built from ordinary pyrender lights and a
// MetallicRoughnessMaterial needs nothing special. Spot lights, shadows and textures are not
// supported (the head uses none).

layout(location = 0) in vec3 position;
#ifdef NORMAL_LOC
layout(location = NORMAL_LOC) in vec3 normal;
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

out vec4 lit_color;

// Diffuse plus specular light arriving from unit direction l (towards the light).
vec3 shade(vec3 albedo, vec3 n, vec3 v, vec3 l, vec3 radiance, float shininess, float ks)
{
    float n_dot_l = max(dot(n, l), 0.0);
    vec3 h = normalize(l + v);
    float spec = ks * pow(max(dot(n, h), 0.0), shininess) * step(1e-4, n_dot_l);
    return radiance * (albedo * n_dot_l + vec3(spec));
}

void main()
{
    mat4 model = M * inst_m;
    vec4 world = model * vec4(position, 1.0);
    gl_Position = P * V * world;

    vec4 base_color = vec4(1.0);
    float roughness = 1.0;
#ifdef USE_METALLIC_MATERIAL
    base_color = material.base_color_factor;
    roughness = material.roughness_factor;
#endif
#ifdef COLOR_0_LOC
    base_color *= color_0;
#endif
    // Colours are given in sRGB; light them in linear space (gamma 2 approximation: cheap).
    vec3 albedo = base_color.rgb * base_color.rgb;
    float shininess = mix(48.0, 4.0, roughness);
    float ks = 0.3 * (1.0 - roughness);

#ifdef NORMAL_LOC
    vec3 n = normalize(mat3(transpose(inverse(model))) * normal);
#else
    vec3 n = vec3(0.0, 0.0, 1.0);
#endif
    vec3 v = normalize(cam_pos - world.xyz);

    vec3 color = ambient_light * albedo + material.emissive_factor;
    for (int i = 0; i < n_directional_lights; i++) {
        vec3 l = -normalize(directional_lights[i].direction);
        vec3 radiance = directional_lights[i].color * directional_lights[i].intensity;
        color += shade(albedo, n, v, l, radiance, shininess, ks);
    }
    for (int i = 0; i < n_point_lights; i++) {
        vec3 to_light = point_lights[i].position - world.xyz;
        float dist2 = max(dot(to_light, to_light), 1e-6);
        vec3 radiance = point_lights[i].color * point_lights[i].intensity / dist2;
        color += shade(albedo, n, v, to_light * inversesqrt(dist2), radiance, shininess, ks);
    }
    lit_color = vec4(sqrt(clamp(color, 0.0, 1.0)), base_color.a);
}
