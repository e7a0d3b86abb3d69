<Lab Name="ciberrato default" Width="28" Height="14">
    <Beacon X="24" Y="7" Height="2"/>
    <Target X="24" Y="7" Radius="2"/>
    <Wall Height="3"><Corner X="7" Y="0"/><Corner X="7.4" Y="0"/><Corner X="7.4" Y="5"/><Corner X="7" Y="5"/></Wall>
    <Wall Height="3"><Corner X="7" Y="9"/><Corner X="7.4" Y="9"/><Corner X="7.4" Y="14"/><Corner X="7" Y="14"/></Wall>
    <Wall Height="3"><Corner X="13" Y="4"/><Corner X="13.4" Y="4"/><Corner X="13.4" Y="10"/><Corner X="13" Y="10"/></Wall>
    <Wall Height="1"><Corner X="17" Y="3"/><Corner X="22" Y="3"/><Corner X="22" Y="3.4"/><Corner X="17" Y="3.4"/></Wall>
    <Wall Height="1"><Corner X="17" Y="10.6"/><Corner X="22" Y="10.6"/><Corner X="22" Y="11"/><Corner X="17" Y="11"/></Wall>
    <Wall Height="3"><Corner X="19.6" Y="5.5"/><Corner X="20" Y="5.5"/><Corner X="20" Y="8.5"/><Corner X="19.6" Y="8.5"/></Wall>
    <Wall Height="1.5"><Corner X="10" Y="2"/><Corner X="12" Y="2"/><Corner X="12" Y="2.4"/><Corner X="10" Y="2.4"/></Wall>
    <Wall Height="1.5"><Corner X="10" Y="11.6"/><Corner X="12" Y="11.6"/><Corner X="12" Y="12"/><Corner X="10" Y="12"/></Wall>
</Lab>
