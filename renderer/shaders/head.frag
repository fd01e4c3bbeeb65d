#version 330 core
// Pass-through fragment shader for head.vert: the lighting was done per vertex.

in vec4 lit_color;
out vec4 frag_color;

void main()
{
    frag_color = lit_color;
}
