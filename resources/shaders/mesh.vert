#version 330 core
// Linear-blend skinning on the GPU: four influences per vertex, the joint matrices
// (world @ inverse bind) arrive as one uniform array each frame.
#ifndef MAX_JOINTS
#define MAX_JOINTS 64
#endif
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_joints;
layout(location = 3) in vec4 a_weights;
layout(location = 4) in vec2 a_uv;

uniform mat4 u_joint[MAX_JOINTS];
uniform mat4 u_view;
uniform mat4 u_projection;

out vec3 v_normal;
out vec3 v_world;
out vec2 v_uv;

void main() {
    mat4 skin = a_weights.x * u_joint[int(a_joints.x)]
              + a_weights.y * u_joint[int(a_joints.y)]
              + a_weights.z * u_joint[int(a_joints.z)]
              + a_weights.w * u_joint[int(a_joints.w)];
    vec4 world = skin * vec4(a_position, 1.0);
    v_world = world.xyz;
    v_uv = a_uv;
    v_normal = mat3(skin) * a_normal;
    gl_Position = u_projection * u_view * world;
}
