<?xml version="1.0" encoding="utf-8"?>
<!--
Mitsuba 3 twin of benches/mitsuba/cornell.toml (McGuire's CornellBox-Original, every
material the MTL's Kd as a two-sided diffuse, the light's Ke as a one-sided area
emitter on the light quad), box filter. The path integrator (max_depth -1: unbounded,
Russian roulette from depth 5, Mitsuba's default); cornell.py passes the direct
integrator to mi.render for the direct-lighting check.
Written by benches/mitsuba/make_scenes.py; do not edit.
-->
<scene version="3.0.0">
    <default name="spp" value="1024"/>
    <default name="seed" value="0"/>
    <default name="sampler" value="independent"/>
    <default name="width" value="128"/>
    <default name="height" value="128"/>
    <default name="max_depth" value="-1"/>
    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="39.3"/>
        <string name="fov_axis" value="y"/>
        <transform name="to_world">
            <lookat origin="0, 1, 3.9" target="0, 1, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="$sampler">
            <integer name="sample_count" value="$spp"/>
            <integer name="seed" value="$seed"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="obj">
        <string name="filename" value="meshes/cornell_floor.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.725, 0.71, 0.68"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/cornell_ceiling.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.725, 0.71, 0.68"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/cornell_backWall.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.725, 0.71, 0.68"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/cornell_rightWall.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.14, 0.45, 0.091"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/cornell_leftWall.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.63, 0.065, 0.05"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/cornell_shortBox.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.725, 0.71, 0.68"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/cornell_tallBox.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.725, 0.71, 0.68"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/cornell_light.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.78, 0.78, 0.78"/>
            </bsdf>
        </bsdf>
        <emitter type="area">
            <rgb name="radiance" value="17, 12, 4"/>
        </emitter>
    </shape>
</scene>
