<Lab Name="ciberrato hard maze" Width="28" Height="14">
    <Beacon X="23" Y="7" Height="2"/>
    <Target X="23" Y="7" Radius="2"/>
    <Wall Height="2.5"><Corner X="4.6" Y="1.5"/><Corner X="5" Y="1.5"/><Corner X="5" Y="14"/><Corner X="4.6" Y="14"/></Wall>
    <Wall Height="5"><Corner X="19" Y="2.5"/><Corner X="19.4" Y="2.5"/><Corner X="19.4" Y="11.5"/><Corner X="19" Y="11.5"/></Wall>
    <Wall Height="5"><Corner X="19" Y="11.1"/><Corner X="26" Y="11.1"/><Corner X="26" Y="11.5"/><Corner X="19" Y="11.5"/></Wall>
    <Wall Height="5"><Corner X="19" Y="2.5"/><Corner X="26" Y="2.5"/><Corner X="26" Y="2.9"/><Corner X="19" Y="2.9"/></Wall>
    <Wall Height="1.5"><Corner X="9" Y="0"/><Corner X="9.4" Y="0"/><Corner X="9.4" Y="9"/><Corner X="9" Y="9"/></Wall>
    <Wall Height="1.5"><Corner X="13" Y="5"/><Corner X="13.4" Y="5"/><Corner X="13.4" Y="14"/><Corner X="13" Y="14"/></Wall>
    <Wall Height="3"><Corner X="16" Y="0"/><Corner X="16.4" Y="0"/><Corner X="16.4" Y="8"/><Corner X="16" Y="8"/></Wall>
</Lab>
