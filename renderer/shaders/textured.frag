#version 330 core
// Fragment shader for textured.vert: the base colour texture (sRGB) times the vertex's lit
// albedo, plus the specular light, back to sRGB with the same gamma 2 approximation.

struct Material {
    vec3 emissive_factor;
#ifdef USE_METALLIC_MATERIAL
    vec4 base_color_factor;
    float metallic_factor;
    float roughness_factor;
#endif
#ifdef HAS_BASE_COLOR_TEX
    sampler2D base_color_texture;
#endif
};

uniform Material material;

in vec2 uv;
in vec4 vertex_albedo;
in vec3 diffuse_light;
in vec3 specular_light;
out vec4 frag_color;

void main()
{
    vec4 albedo = vertex_albedo;
#ifdef HAS_BASE_COLOR_TEX
    vec4 texel = texture(material.base_color_texture, uv);
    albedo *= vec4(texel.rgb * texel.rgb, texel.a);
#endif
    vec3 color = albedo.rgb * diffuse_light + specular_light;
    frag_color = vec4(sqrt(clamp(color, 0.0, 1.0)), albedo.a);
}
